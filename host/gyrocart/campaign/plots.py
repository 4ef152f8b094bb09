"""The campaign's figures: success against each varied parameter, and the failures in
the plane of the two most influential parameters (stats.sensitivity's first two)."""

import math

import numpy as np

BINS = 10


def _values(rows, name):
    return np.array([float(r[name]) if r[name] not in ("", None) else math.nan for r in rows])


def success_vs_params(rows, names, path):
    """One panel per parameter: each run at its value (pass at 1, fail at 0, jittered)
    and the success rate in BINS bins of equal counts."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    counted = [r for r in rows if r["outcome"] in ("pass", "fail")]
    ok = np.array([r["outcome"] == "pass" for r in counted], float)
    n = max(1, len(names))
    cols = min(3, n)
    nrows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.2 * nrows), squeeze=False)
    rng = np.random.default_rng(0)
    for ax, name in zip(axes.flat, names):
        x = _values(counted, name)
        ax.scatter(x, ok + rng.uniform(-0.04, 0.04, len(ok)), s=6, c=np.where(ok > 0, "tab:green", "tab:red"),
                   alpha=0.5, lw=0)
        if len(x) >= BINS:
            order = np.argsort(x)
            for chunk in np.array_split(order, BINS):
                if len(chunk):
                    ax.plot([x[chunk].min(), x[chunk].max()], [ok[chunk].mean()] * 2, "k-", lw=2)
        ax.set_xlabel(name)
        ax.set_ylabel("success")
        ax.set_ylim(-0.1, 1.1)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def failures_plane(rows, xname, yname, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    counted = [r for r in rows if r["outcome"] in ("pass", "fail")]
    x, y = _values(counted, xname), _values(counted, yname)
    fail = np.array([r["outcome"] == "fail" for r in counted])
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    ax.scatter(x[~fail], y[~fail], s=8, c="tab:green", alpha=0.5, lw=0, label="pass")
    ax.scatter(x[fail], y[fail], s=18, c="tab:red", marker="x", label="fail")
    ax.set_xlabel(xname)
    ax.set_ylabel(yname)
    ax.legend(loc="best")
    ax.set_title("failures in the plane of the two most influential parameters", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
