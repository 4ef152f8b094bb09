"""A robust design: the gains and friction compensation that maximize a campaign's success
rate (`gyrocart model design --robust CAMPAIGN`).

The candidates are the campaign's SI gains (K_alpha, C_alpha, K_phi) scaled by the
factors of GRID, each with the campaign's friction compensation (its [compensation], else
the scenario's, else the firmware's defaults) and with its dither amplitude replaced by
each of DITHER_NM; a candidate is kept only if the linear closed loop of the nominal cart
is stable with its gains and it fits the firmware's parameters.  Every candidate runs on
the same samples (the campaign's first n runs: common random numbers, so the candidates
differ by their design, not by their luck), model-only (the firmware's fixed-point law
with its compensation; docs/campaign.md); the best FINALISTS, and the campaign's own
design, are then run on n fresh samples (the runs n .. 2n - 1), and the best of those is
the answer: its success rate there is not inflated by the choice.  The runs go to the
same cluster as a campaign's.

Not searched: a gain schedule (a campaign with a [[schedule]] is refused), and the
compensation's feed-forward terms (coulomb, viscous: kept as the campaign has them).
"""

import dataclasses
import itertools
import math

from ..errors import InputFileError, UsageError
from . import stats

GRID = {"K_alpha": (0.5, 1.0, 2.0), "C_alpha": (0.7, 1.0, 1.5), "K_phi": (1.0, 1.3, 1.7, 2.2)}
DITHER_NM = (0.0, 0.1, 0.2, 0.3)     # N m at the gimbal axis (the firmware's default: 0.2)
FINALISTS = 3


def candidates(camp, cart, table, grid=None, dithers=None):
    """[(label, SI gains, Compensation, raw parameters)]: the campaign's first, then the
    stable scaled gains with each dither amplitude."""
    from ..hil import gains as G
    from ..model import linear
    base = camp.gains_si
    if not base or any(k not in base for k in ("K_alpha", "C_alpha", "K_phi")):
        raise UsageError("--robust: the campaign needs SI gains ([gains] of the campaign or the "
                         "scenario), not a [[schedule]]")
    grid = GRID if grid is None else grid
    dithers = DITHER_NM if dithers is None else dithers
    comp0 = camp.compensation

    def raw(g, comp):
        return dict(G.to_raw(cart, g, table, camp.path), **G.compensation_to_raw(cart, comp, table, camp.path))

    out = [("campaign's", dict(base), comp0, raw(base, comp0))]
    names = list(grid)
    for fs in itertools.product(*(grid[n] for n in names)):
        g = dict(base)
        for n, f in zip(names, fs):
            g[n] = base[n] * f
        if not linear.is_stable(cart, g["K_alpha"], g["C_alpha"], g["K_phi"], g.get("K_phidot", 0.0)):
            continue
        label = " ".join("%s x%g" % (n, f) for n, f in zip(names, fs) if f != 1.0)
        for d in (comp0.dither,) + tuple(x for x in dithers if x != comp0.dither):
            if all(f == 1.0 for f in fs) and d == comp0.dither:
                continue                  # the campaign's own design, first
            comp = dataclasses.replace(comp0, dither=d)
            try:
                r = raw(g, comp)
            except InputFileError:
                continue
            lab = " ".join(x for x in (label, "" if d == comp0.dither else "dither %g" % d) if x)
            out.append((lab, g, comp, r))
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
    for c, (_, _, _, raw) in enumerate(cands):
        cc = dataclasses.replace(camp, fw_params=dict(camp.fw_params, **raw))
        for i in indices:
            jobs.append(job(cc, "model", i, root, elf))
            owner.append(c)
    rows = {}
    for c, row in zip(owner, mapper(jobs)):
        rows.setdefault(c, []).append(row)
    return {c: _score(r) for c, r in rows.items()}


def design(camp, cart, table, n, mapper, root, elf, grid=None, dithers=None):
    """The search; returns dict(candidates, stage1, stage2, best)."""
    cands = candidates(camp, cart, table, grid, dithers)
    s1 = evaluate(camp, cands, range(n), mapper, root, elf)
    order = sorted(range(len(cands)), key=lambda c: (-s1[c]["rate"], s1[c]["median_settle_s"]))
    final = [c for c in order if c != 0][:FINALISTS]
    s2 = evaluate(camp, [cands[c] for c in [0] + final], range(n, 2 * n), mapper, root, elf)
    s2 = {c: s2[k] for k, c in enumerate([0] + final)}
    best = max(s2, key=lambda c: (s2[c]["rate"], -s2[c]["median_settle_s"], c == 0))
    return dict(candidates=cands, stage1=s1, stage2=s2, best=best)


def cluster_mapper(client, progress=True):
    """Runs jobs on the cluster, at most a window in flight; rows in the order of the jobs
    (a progress line per stage on standard error)."""
    from dask.distributed import as_completed
    from .cluster import WINDOW_PER_WORKER, Progress, lost_row
    from .runs import execute

    def run(jobs):
        prog = Progress(len(jobs), 0) if progress else None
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
            if prog is not None:
                prog.add(out[k])
            nxt = next(it, None)
            if nxt is not None:
                ac.add(submit(*nxt))
        return out
    return run


def _g(g, comp):
    return ", ".join(["%s = %.5g" % (k, g[k]) for k in ("K_alpha", "C_alpha", "K_phi", "K_phidot") if k in g]
                     + ["dither %.3g N m" % comp.dither])


def format_result(res, n):
    cands, s1, s2, best = res["candidates"], res["stage1"], res["stage2"], res["best"]
    out = ["robust design: %d candidates (gains, dither) on the same %d samples (model only), the best %d "
           "and the campaign's on %d fresh ones" % (len(cands), n, FINALISTS, n)]
    out.append("  %-40s %-15s %-15s %s" % ("candidate", "samples 0..%d" % (n - 1),
                                           "fresh %d..%d" % (n, 2 * n - 1), "design"))
    shown = sorted(s1, key=lambda c: (c not in s2, -s1[c]["rate"]))
    for c in shown[:FINALISTS + 6]:
        a = s1[c]
        b = s2.get(c)
        out.append("  %-40s %-15s %-15s %s" % (
            cands[c][0] + (" <- best" if c == best else ""), "%d/%d" % (a["passed"], a["counted"]),
            "%d/%d" % (b["passed"], b["counted"]) if b else "", _g(cands[c][1], cands[c][2])))
    b, o = s2[best], s2[0]
    out.append("  best on the fresh samples: %.1f %% (Wilson %.1f .. %.1f %%) against the campaign's design's "
               "%.1f %% (%.1f .. %.1f %%)" % (100 * b["rate"], 100 * b["wilson95"][0], 100 * b["wilson95"][1],
                                             100 * o["rate"], 100 * o["wilson95"][0], 100 * o["wilson95"][1]))
    return "\n".join(out)


def robust_campaign_doc(camp, gains, comp):
    """The campaign file with the robust [gains] and [compensation] (to check them on the HIL)."""
    from ..tomlfile import read_toml
    import os
    doc = read_toml(camp.path, "campaign file")
    doc["name"] = camp.name + "-robust"
    doc["scenario"] = os.path.abspath(camp.scenario_path)
    if "cart_file" in doc:
        doc["cart_file"] = os.path.abspath(camp.cart_path)
    doc["gains"] = {k: float(v) for k, v in gains.items()}
    doc["compensation"] = {k: (int(v) if k == "dither_ticks" else float(v)) for k, v in comp.as_dict().items()}
    return doc
