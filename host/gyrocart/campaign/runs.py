"""One run of a campaign, as a worker makes it: the sample's files, the run, its row.

execute(job) is what the cluster calls; a job is a plain dict (it travels to the
workers): mode ("hil" or "model"), index, seed, values, the sample's scenario and cart
documents, the repository root and the firmware ELF.  The row holds the outcome:

  outcome      "pass", "fail", or "invalid" (the sample makes no cart or scenario: a
               normal drew a negative mass, say; its reason in `note`), or "error" (the
               run itself failed: a bug, reported with its exception)
  passed       1 for pass, 0 for fail, empty otherwise
  failed       the criteria that failed, separated by ";"
  final_state, settled, settle_time_s, max_phi_deg, max_alpha_deg, fall_time_s
  residual_deg half the peak-to-peak of phi over the run's last RESIDUAL_S seconds (the
               oscillation left: the stick-slip limit cycle), empty unless still BALANCING
  wall_s       the run's wall time in the worker; worker: its host and process id
"""

import math
import os
import socket
import tempfile
import time

import numpy as np

from ..errors import InputFileError

RESIDUAL_S = 2.0
RESULT_COLUMNS = ("outcome", "passed", "failed", "final_state", "settled", "settle_time_s",
                  "max_phi_deg", "max_alpha_deg", "fall_time_s", "residual_deg", "wall_s", "worker", "note")
MODEL_CRITERIA = ("final_state", "settle_within_s", "max_phi_deg", "max_alpha_deg", "rest", "cycle_phi_deg")


def residual_deg(t, phi, duration):
    """Half peak-to-peak of phi (deg) over the last RESIDUAL_S s of a run that lasted."""
    if len(t) == 0 or t[-1] < duration - 1e-9:
        return math.nan
    sel = t >= t[-1] - RESIDUAL_S
    return float(0.5 * np.degrees(np.max(phi[sel]) - np.min(phi[sel])))


def _hil(scn, job, table):
    from ..hil import results
    from ..hil.runner import Runner, c_plant_available
    run = Runner(scn, job["elf"], pin=False, plant="c" if c_plant_available() else "python").run()
    cart = scn.make_cart()
    lim = results.phi_limit_rad(scn, table, cart)
    s = results.summarize(run, lim)
    crit = results.check_criteria(run, s, lim)
    R = run.rows
    mask = R["t"] >= 0
    return dict(crit=crit, final_state=s["final_state"], settled=s["settled"],
                settle_time_s=s["settle_time_s"], max_phi_deg=s["max_abs_phi_deg"],
                max_alpha_deg=s["max_abs_alpha_deg"], fall_time_s=s.get("fall_time_s"),
                residual_deg=residual_deg(R["t"][mask], R["phi"][mask], scn.duration)
                if s["final_state"] == "BALANCING" else math.nan)


def model_criteria(scn, res):
    """[(criterion, passed, detail)]: the scenario's criteria a model run can answer."""
    from ..hil.results import REST_AFTER_S, settle_time
    c = scn.criteria
    t, phi, alpha = res["t"], res["phi"], res["alpha"]
    out = []
    if c["final_state"] != "any":
        want = c["final_state"].upper()
        out.append(("final_state", res["final_state"] == want, "want %s, got %s" % (want, res["final_state"])))
    settled, ts = settle_time(t, phi, math.radians(c["settle_tol_deg"]))
    res["settled"], res["settle_time_s"] = bool(settled), (round(ts, 4) if settled else None)
    if c["settle_within_s"] >= 0:
        out.append(("settle_within_s", bool(settled) and ts <= c["settle_within_s"], "settled=%s in %s s"
                    % (bool(settled), res["settle_time_s"])))
    mp, ma = float(np.degrees(np.max(np.abs(phi)))), float(np.degrees(np.max(np.abs(alpha))))
    res["max_phi_deg"], res["max_alpha_deg"] = mp, ma
    if c["max_phi_deg"] < 1e9:
        out.append(("max_phi_deg", mp <= c["max_phi_deg"], "max |phi| %.3f deg" % mp))
    if c["max_alpha_deg"] < 1e9:
        out.append(("max_alpha_deg", ma <= c["max_alpha_deg"], "max |alpha| %.3f deg" % ma))
    # at rest from rest_after_s on, as hil.results.check_criteria (a run that ended before fails)
    if c["rest_after_s"] >= 0 or c["cycle_phi_deg"] > 0:
        after = c["rest_after_s"] if c["rest_after_s"] >= 0 else REST_AFTER_S
        sel = t >= after
        if not np.any(sel):
            out.append(("rest", False, "the run ends before %g s" % after))
        else:
            rp, ra = float(np.degrees(np.max(np.abs(phi[sel])))), float(np.degrees(np.max(np.abs(alpha[sel]))))
            if c["rest_after_s"] >= 0:
                out.append(("rest", rp < c["rest_phi_deg"] and ra < c["rest_alpha_deg"],
                            "from %g s on max |phi| %.3f deg, max |alpha| %.3f deg" % (after, rp, ra)))
            if c["cycle_phi_deg"] > 0:
                out.append(("cycle_phi_deg", rp >= c["cycle_phi_deg"], "from %g s on max |phi| %.3f deg"
                            % (after, rp)))
    return out


def _model(scn, job, table):
    from . import modelrun
    res = modelrun.run(scn, table)
    crit = model_criteria(scn, res)
    return dict(crit=crit, final_state=res["final_state"], settled=res["settled"],
                settle_time_s=res["settle_time_s"], max_phi_deg=res["max_phi_deg"],
                max_alpha_deg=res["max_alpha_deg"], fall_time_s=res["fall_time"],
                residual_deg=residual_deg(res["t"], res["phi"], scn.duration)
                if res["final_state"] == "BALANCING" else math.nan)


def execute(job):
    """The row of one run (a dict: index, seed, the values, RESULT_COLUMNS)."""
    from ..hil.fwparams import load_table
    from .samples import load_sample
    t0 = time.perf_counter()
    row = dict(index=job["index"], seed=job["seed"], **job["values"])
    row.update({k: "" for k in RESULT_COLUMNS})
    row["worker"] = "%s:%d" % (socket.gethostname(), os.getpid())
    table = load_table(job["elf"])
    try:
        with tempfile.TemporaryDirectory(prefix="gyrocart-run-") as d:
            try:
                scn = load_sample(d, job["scn_doc"], job["cart_doc"], job["root"], table)
            except InputFileError as exc:
                row.update(outcome="invalid", note=str(exc).replace(d + "/", ""))
                return row
            out = (_hil if job["mode"] == "hil" else _model)(scn, job, table)
    except Exception as exc:          # the run's own failure, reported in its row
        row.update(outcome="error", note="%s: %s" % (type(exc).__name__, exc))
        return row
    crit = out.pop("crit")
    ok = all(c[1] for c in crit)
    row.update(out)
    row.update(outcome="pass" if ok else "fail", passed=int(ok),
               failed=";".join(c[0] for c in crit if not c[1]),
               wall_s=round(time.perf_counter() - t0, 3))
    return row
