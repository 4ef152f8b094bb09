"""What a campaign's rows say: the success rate with its Wilson interval, the
distributions of settle time and residual oscillation, the worst cases, and which
parameters matter (a sensitivity ranking).

Only runs that ended in pass or fail count; invalid samples and errors are reported
beside them.  The sensitivity of a parameter is the coefficient of a logistic regression
of failure on all varied parameters, standardized (so a coefficient is the change in the
log-odds of failing per standard deviation of that parameter), with a small ridge
penalty so that a cleanly separated failure region still gives finite numbers; Spearman's
rank correlation of each parameter with failure is given beside it.
"""

import math

import numpy as np

Z95 = 1.959963984540054
RIDGE = 0.1                   # L2 penalty on the standardized coefficients (log-odds per sd)^2


def wilson(k, n, z=Z95):
    """The Wilson score interval (95 %) of a proportion k/n: (low, high)."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def _num(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return math.nan
    return x


def _percentiles(x):
    x = np.asarray([v for v in x if math.isfinite(v)])
    if len(x) == 0:
        return None
    q = np.percentile(x, [0, 5, 50, 95, 100])
    return dict(n=int(len(x)), min=float(q[0]), p5=float(q[1]), median=float(q[2]), p95=float(q[3]),
                max=float(q[4]), mean=float(np.mean(x)))


def logistic(X, y, ridge=RIDGE):
    """Coefficients (intercept first) of a ridge-penalized logistic regression of y on X."""
    from scipy.optimize import minimize
    n, k = X.shape
    A = np.hstack([np.ones((n, 1)), X])

    def f(b):
        z = A @ b
        nll = np.sum(np.logaddexp(0.0, z) - y * z)
        g = A.T @ (1.0 / (1.0 + np.exp(-z)) - y)
        pen = ridge * np.sum(b[1:] ** 2)
        g[1:] += 2 * ridge * b[1:]
        return nll + pen, g

    r = minimize(f, np.zeros(k + 1), jac=True, method="L-BFGS-B")
    return r.x


def sensitivity(rows, names):
    """[{param, coef, spearman}] sorted by |coef|, most influential first (None if
    nothing can be said: fewer than two outcomes of each kind, or nothing varied)."""
    from scipy.stats import spearmanr
    counted = [r for r in rows if r["outcome"] in ("pass", "fail")]
    y = np.array([r["outcome"] == "fail" for r in counted], float)
    if not names or len(counted) < 4 or y.sum() < 2 or (1 - y).sum() < 2:
        return None
    X = np.array([[_num(r[n]) for n in names] for r in counted])
    sd = X.std(axis=0)
    keep = [j for j in range(len(names)) if sd[j] > 0]
    if not keep:
        return None
    Xs = (X[:, keep] - X[:, keep].mean(axis=0)) / sd[keep]
    b = logistic(Xs, y)
    out = []
    for c, j in zip(b[1:], keep):
        rho = spearmanr(X[:, j], y).statistic
        out.append(dict(param=names[j], coef=float(c), spearman=float(rho)))
    out.sort(key=lambda d: -abs(d["coef"]))
    return out


def summarize(rows, names, worst=5):
    """The summary (a dict, also written as JSON)."""
    by = {}
    for r in rows:
        by.setdefault(r["outcome"], []).append(r)
    npass, nfail = len(by.get("pass", [])), len(by.get("fail", []))
    n = npass + nfail
    lo, hi = wilson(npass, n)
    counted = by.get("pass", []) + by.get("fail", [])
    # the worst: failures first (the farthest fall first), then the slowest to settle
    def badness(r):
        return (r["outcome"] == "pass", -(_num(r["max_phi_deg"]) if math.isfinite(_num(r["max_phi_deg"])) else 1e9),
                -(_num(r["settle_time_s"]) if math.isfinite(_num(r["settle_time_s"])) else 1e9))
    worst_rows = sorted(counted, key=badness)[:worst]
    return dict(
        runs=len(rows), counted=n, passed=npass, failed=nfail,
        invalid=len(by.get("invalid", [])), errors=len(by.get("error", [])),
        success_rate=npass / n if n else None, wilson95=[lo, hi],
        settle_time_s=_percentiles(_num(r["settle_time_s"]) for r in counted),
        residual_deg=_percentiles(_num(r["residual_deg"]) for r in counted),
        max_phi_deg=_percentiles(_num(r["max_phi_deg"]) for r in counted),
        failed_criteria=_count_criteria(by.get("fail", [])),
        worst=[{k: r[k] for k in ["index", "seed"] + list(names) + ["outcome", "failed", "max_phi_deg",
                                                                   "settle_time_s", "residual_deg"]}
               for r in worst_rows],
        sensitivity=sensitivity(rows, names),
        invalid_notes=sorted({r["note"] for r in by.get("invalid", [])})[:5],
        error_notes=sorted({r["note"] for r in by.get("error", [])})[:5],
    )


def _count_criteria(rows):
    out = {}
    for r in rows:
        for c in filter(None, str(r["failed"]).split(";")):
            out[c] = out.get(c, 0) + 1
    return out


def _dist_line(label, d, unit):
    if not d:
        return "  %-22s -" % label
    return "  %-22s median %.3g %s, 5-95 %% %.3g .. %.3g, max %.3g (%d runs)" % (
        label, d["median"], unit, d["p5"], d["p95"], d["max"], d["n"])


def format_summary(s, title):
    out = [title]
    if s["counted"]:
        out.append("  success %d of %d = %.1f %%, 95 %% interval (Wilson) %.1f .. %.1f %%"
                   % (s["passed"], s["counted"], 100 * s["success_rate"], 100 * s["wilson95"][0],
                      100 * s["wilson95"][1]))
    else:
        out.append("  no run passed or failed")
    if s["invalid"]:
        out.append("  %d samples made no valid cart or scenario (not counted), e.g. %s"
                   % (s["invalid"], s["invalid_notes"][0]))
    if s["errors"]:
        out.append("  %d runs ended in an error (not counted), e.g. %s" % (s["errors"], s["error_notes"][0]))
    if s["failed_criteria"]:
        out.append("  failed criteria: " + ", ".join("%s x%d" % kv for kv in sorted(s["failed_criteria"].items())))
    out.append(_dist_line("settle time", s["settle_time_s"], "s"))
    out.append(_dist_line("residual oscillation", s["residual_deg"], "deg"))
    out.append(_dist_line("max |phi|", s["max_phi_deg"], "deg"))
    if s["sensitivity"]:
        out.append("  sensitivity (failure log-odds per sd; Spearman rho with failure):")
        for d in s["sensitivity"]:
            out.append("    %-32s %+8.3f   rho %+.3f" % (d["param"], d["coef"], d["spearman"]))
    if s["worst"]:
        out.append("  worst runs:")
        for r in s["worst"]:
            out.append("    run %s (%s%s): max |phi| %s deg, settle %s s" % (
                r["index"], r["outcome"], ": " + r["failed"] if r["failed"] else "",
                _short(r["max_phi_deg"]), _short(r["settle_time_s"])))
    return "\n".join(out)


def _short(v):
    x = _num(v)
    return "-" if not math.isfinite(x) else "%.3g" % x
