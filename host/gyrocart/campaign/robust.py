"""A robust gain set: the gains that maximize a campaign's success rate.

The candidates are the campaign's SI gains (K_alpha, C_alpha, K_phi) scaled by the
factors of GRID, each kept only if the linear closed loop of the nominal cart is stable
with it and it fits the firmware's parameters.  Every candidate runs on the same samples
(the campaign's first n runs: common random numbers, so the candidates differ by their
gains, not by their luck), model-only (the firmware's fixed-point law; docs/campaign.md);
the best FINALISTS, and the campaign's own gains, are then run on n fresh samples (the
runs n .. 2n - 1), and the best of those is the answer: its success rate there is not
inflated by the choice.  The runs go to the same cluster as a campaign's.

Not searched (yet): the firmware's friction compensation and a gain schedule.
"""

import dataclasses
import itertools
import math

from ..errors import InputFileError, UsageError
from . import stats

GRID = {"K_alpha": (0.5, 1.0, 2.0), "C_alpha": (0.7, 1.0, 1.5), "K_phi": (1.0, 1.3, 1.7, 2.2)}
FINALISTS = 3


def candidates(camp, cart, table, grid=None):
    """[(label, SI gains, raw gains)]: the campaign's first, then the stable scaled ones."""
    from ..hil import gains as G
    from ..model import linear
    base = camp.gains_si
    if not base or any(k not in base for k in ("K_alpha", "C_alpha", "K_phi")):
        raise UsageError("--robust: the campaign needs SI gains ([gains] of the campaign or the "
                         "scenario), not a [[schedule]]")
    grid = GRID if grid is None else grid
    out = [("campaign's", dict(base), G.to_raw(cart, base, table, camp.path))]
    names = list(grid)
    for fs in itertools.product(*(grid[n] for n in names)):
        if all(f == 1.0 for f in fs):
            continue
        g = dict(base)
        for n, f in zip(names, fs):
            g[n] = base[n] * f
        if not linear.is_stable(cart, g["K_alpha"], g["C_alpha"], g["K_phi"], g.get("K_phidot", 0.0)):
            continue
        try:
            raw = G.to_raw(cart, g, table, camp.path)
        except InputFileError:
            continue
        out.append((" ".join("%s x%g" % (n, f) for n, f in zip(names, fs) if f != 1.0), g, raw))
    return out


def _score(rows):
    k = sum(r["outcome"] == "pass" for r in rows)
    n = sum(r["outcome"] in ("pass", "fail") for r in rows)
    settle = sorted(float(r["settle_time_s"]) for r in rows
                    if r["outcome"] == "pass" and r["settle_time_s"] not in ("", None))
    med = settle[len(settle) // 2] if settle else math.inf
    return dict(passed=k, counted=n, rate=k / n if n else 0.0, wilson95=list(stats.wilson(k, n)),
                median_settle_s=med)


def evaluate(camp, cands, indices, mapper, root, elf):
    """{candidate number: score} over the runs `indices`, every candidate on the same samples."""
    from .cluster import job
    jobs, owner = [], []
    for c, (_, _, raw) in enumerate(cands):
        cc = dataclasses.replace(camp, fw_params=dict(camp.fw_params, **raw))
        for i in indices:
            jobs.append(job(cc, "model", i, root, elf))
            owner.append(c)
    rows = {}
    for c, row in zip(owner, mapper(jobs)):
        rows.setdefault(c, []).append(row)
    return {c: _score(r) for c, r in rows.items()}


def design(camp, cart, table, n, mapper, root, elf, grid=None):
    """The search; returns dict(candidates, stage1, stage2, best, campaign)."""
    cands = candidates(camp, cart, table, grid)
    s1 = evaluate(camp, cands, range(n), mapper, root, elf)
    order = sorted(range(len(cands)), key=lambda c: (-s1[c]["rate"], s1[c]["median_settle_s"]))
    final = [c for c in order if c != 0][:FINALISTS]
    s2 = evaluate(camp, [cands[c] for c in [0] + final], range(n, 2 * n), mapper, root, elf)
    s2 = {c: s2[k] for k, c in enumerate([0] + final)}
    best = max(s2, key=lambda c: (s2[c]["rate"], -s2[c]["median_settle_s"], c == 0))
    return dict(candidates=cands, stage1=s1, stage2=s2, best=best)


def cluster_mapper(client):
    """Runs jobs on the cluster, at most a window in flight; rows in the order of the jobs."""
    from dask.distributed import as_completed
    from .cluster import WINDOW_PER_WORKER, lost_row
    from .runs import execute

    def run(jobs):
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        window = WINDOW_PER_WORKER * n_workers
        out = [None] * len(jobs)
        it = iter(enumerate(jobs))
        where = {}

        def submit(k, j):
            f = client.submit(execute, j, pure=False)
            where[f.key] = k
            return f

        ac = as_completed([submit(k, j) for _, (k, j) in zip(range(window), it)])
        for f in ac:
            k = where.pop(f.key)
            try:
                out[k] = f.result()
            except Exception as exc:
                out[k] = lost_row(jobs[k], exc)
            f.release()
            nxt = next(it, None)
            if nxt is not None:
                ac.add(submit(*nxt))
        return out
    return run


def _g(g):
    return ", ".join("%s = %.5g" % (k, g[k]) for k in ("K_alpha", "C_alpha", "K_phi", "K_phidot") if k in g)


def format_result(res, n):
    cands, s1, s2, best = res["candidates"], res["stage1"], res["stage2"], res["best"]
    out = ["robust gains: %d candidates on the same %d samples (model only), the best %d and the "
           "campaign's on %d fresh ones" % (len(cands), n, FINALISTS, n)]
    out.append("  %-34s %-15s %-15s %s" % ("candidate", "samples 0..%d" % (n - 1),
                                           "fresh %d..%d" % (n, 2 * n - 1), "gains"))
    shown = sorted(s1, key=lambda c: (c not in s2, -s1[c]["rate"]))
    for c in shown[:FINALISTS + 6]:
        a = s1[c]
        b = s2.get(c)
        out.append("  %-34s %-15s %-15s %s" % (
            cands[c][0] + (" <- best" if c == best else ""), "%d/%d" % (a["passed"], a["counted"]),
            "%d/%d" % (b["passed"], b["counted"]) if b else "", _g(cands[c][1])))
    b, o = s2[best], s2[0]
    out.append("  best on the fresh samples: %.1f %% (Wilson %.1f .. %.1f %%) against the campaign's gains' "
               "%.1f %% (%.1f .. %.1f %%)" % (100 * b["rate"], 100 * b["wilson95"][0], 100 * b["wilson95"][1],
                                             100 * o["rate"], 100 * o["wilson95"][0], 100 * o["wilson95"][1]))
    return "\n".join(out)


def robust_campaign_doc(camp, gains):
    """The campaign file with the robust [gains] (to check them on the HIL)."""
    from ..tomlfile import read_toml
    import os
    doc = read_toml(camp.path, "campaign file")
    doc["name"] = camp.name + "-robust"
    doc["scenario"] = os.path.abspath(camp.scenario_path)
    if "cart_file" in doc:
        doc["cart_file"] = os.path.abspath(camp.cart_path)
    doc["gains"] = {k: float(v) for k, v in gains.items()}
    return doc
