"""What a run means: settle time, extremes, faults, and the scenario's pass criteria.

Everything is computed from the recorded rows (runner.Run.rows) over scenario
time t >= 0 (after release), and from the firmware's own telemetry for its state.
"""

import math

import numpy as np

from . import frames

SETTLE_HOLD_S = 0.5        # |phi| must stay inside the tolerance at least this long to count
REST_AFTER_S = 3.0         # the residual oscillation is reported from here on (criteria.rest_after_s if set)


def settle_time(t, phi, tol):
    """(settled, time): the time after which |phi| <= tol until the end of the run.

    Settled only if that leaves at least SETTLE_HOLD_S of the run inside the tolerance."""
    if len(t) == 0:
        return False, math.nan
    out = np.nonzero(np.abs(phi) > tol)[0]
    ts = t[0] if len(out) == 0 else (t[out[-1] + 1] if out[-1] + 1 < len(t) else math.inf)
    ok = math.isfinite(ts) and t[-1] - ts >= SETTLE_HOLD_S
    return ok, max(0.0, float(ts)) if math.isfinite(ts) else math.nan


def rest(t, phi, alpha, duty, brake, after_s):
    """The residual oscillation from after_s on: max |phi|, max |alpha| (deg) and the gimbal
    duty's RMS (% of full, what holding it costs); None if the run ends before after_s."""
    sel = t >= after_s
    if not np.any(sel):
        return None
    d = np.where(brake[sel], 0.0, duty[sel])
    return {"after_s": float(after_s),
            "max_abs_phi_deg": float(np.degrees(np.max(np.abs(phi[sel])))),
            "max_abs_alpha_deg": float(np.degrees(np.max(np.abs(alpha[sel])))),
            "gimbal_duty_rms_pct": float(100.0 * np.sqrt(np.mean(d * d)))}


def fall_time(t, phi, limit):
    idx = np.nonzero(np.abs(phi) >= limit)[0]
    return float(t[idx[0]]) if len(idx) else None


def phi_limit_rad(scenario, table, cart):
    """The supervisor's tilt limit (phi_limit counts: the scenario's value or the default) in rad."""
    raw = scenario.firmware["params"].get("phi_limit", table["phi_limit"].default)
    return raw * 2.0 * math.pi / cart.tilt_cpr


def summarize(run, phi_limit_rad=None):
    """A dict for people and --json."""
    scn = run.scenario
    R = run.rows
    mask = R["t"] >= 0 if len(R["t"]) else np.zeros(0, bool)
    t, phi, alpha = R["t"][mask], R["phi"][mask], R["alpha"][mask]
    tol = math.radians(scn.criteria["settle_tol_deg"])
    settled, ts = settle_time(t, phi, tol)
    states = [frames.STATES[s] if 0 <= s < len(frames.STATES) else str(s) for s in R["state"][mask]] \
        if len(t) else []
    last_tel = run.telemetry[-1][1] if run.telemetry else None
    faults = [text for _, text in run.events if text.startswith(("fault", "MCU"))]
    s = {
        "scenario": scn.name,
        "duration_s": float(t[-1]) if len(t) else 0.0,
        "settled": bool(settled),
        "settle_time_s": None if not settled else round(ts, 4),
        "max_abs_phi_deg": float(np.degrees(np.max(np.abs(phi)))) if len(t) else None,
        "max_abs_alpha_deg": float(np.degrees(np.max(np.abs(alpha)))) if len(t) else None,
        "final_phi_deg": float(np.degrees(phi[-1])) if len(t) else None,
        "rest": rest(t, phi, alpha, R["gimbal_cmd"][mask], R["gimbal_brake"][mask],
                     scn.criteria["rest_after_s"] if scn.criteria["rest_after_s"] >= 0 else REST_AFTER_S)
        if len(t) else None,
        "final_state": states[-1] if states and states[-1] != "-1" else None,
        "firmware_faults": last_tel.faults if last_tel else None,
        "injected_faults": faults,
        "resets": run.resets,
        "mcu_stopped": run.dead,
        "telemetry_frames": len(run.telemetry),
        "sim_s": run.sim_s,
        "wall_s": run.wall_s,
        "speed_factor": run.sim_s / run.wall_s if run.wall_s > 0 else None,
        "phase_locked": run.phase_locked,
        "late_ticks": run.late_ticks,
        "reset_hold_s": run.reset_hold_s,
        "resumes": run.resumes,
        "bridges": run.bridges,
        # the harness's truth: the closest two gimbal edges (as a rate), the most edges in
        # one tick, and double transitions it put on the pins against the firmware's count
        "gimbal_encoder": run.gimbal_encoder,
    }
    if phi_limit_rad is not None:
        s["fall_time_s"] = fall_time(t, phi, phi_limit_rad)
    return s


def check_criteria(run, summary, phi_limit_rad):
    """[(criterion, passed, detail)] for the scenario's [criteria]."""
    c = run.scenario.criteria
    R = run.rows
    mask = R["t"] >= 0
    t = R["t"][mask]
    out = []
    want = c["final_state"]
    if want != "any":
        got = summary["final_state"]
        if got is None:
            out.append(("final_state", False, "want %s, but the firmware sent no telemetry" % want.upper()))
        else:
            out.append(("final_state", got == want.upper(), "want %s, got %s" % (want.upper(), got)))
    if c["settle_within_s"] >= 0:
        ok = summary["settled"] and summary["settle_time_s"] <= c["settle_within_s"]
        out.append(("settle_within_s", ok, "settled=%s in %s s (limit %g s, tol %g deg)" % (
            summary["settled"], summary["settle_time_s"], c["settle_within_s"], c["settle_tol_deg"])))
    if c["max_phi_deg"] < 1e9:
        m = summary["max_abs_phi_deg"]
        out.append(("max_phi_deg", m is not None and m <= c["max_phi_deg"],
                    "max |phi| %.3f deg (limit %g)" % (m or 0, c["max_phi_deg"])))
    if c["max_alpha_deg"] < 1e9:
        m = summary["max_abs_alpha_deg"]
        out.append(("max_alpha_deg", m is not None and m <= c["max_alpha_deg"],
                    "max |alpha| %.3f deg (limit %g)" % (m or 0, c["max_alpha_deg"])))
    if c["rest_after_s"] >= 0 or c["cycle_phi_deg"] > 0:
        r = summary["rest"]
        if r is None:
            out.append(("rest", False, "the run ends before %g s" % (
                c["rest_after_s"] if c["rest_after_s"] >= 0 else REST_AFTER_S)))
        else:
            if c["rest_after_s"] >= 0:
                ok = r["max_abs_phi_deg"] < c["rest_phi_deg"] and r["max_abs_alpha_deg"] < c["rest_alpha_deg"]
                out.append(("rest", ok, "from %g s on max |phi| %.3f deg, max |alpha| %.3f deg (limits %g, %g)"
                            % (r["after_s"], r["max_abs_phi_deg"], r["max_abs_alpha_deg"],
                               c["rest_phi_deg"], c["rest_alpha_deg"])))
            if c["cycle_phi_deg"] > 0:
                out.append(("cycle_phi_deg", r["max_abs_phi_deg"] >= c["cycle_phi_deg"],
                            "from %g s on max |phi| %.3f deg (a limit cycle: at least %g)"
                            % (r["after_s"], r["max_abs_phi_deg"], c["cycle_phi_deg"])))
    if want == "fallen":
        tf = fall_time(t, R["phi"][mask], phi_limit_rad)
        if tf is None:
            out.append(("gimbal_safe", False, "the cart never reached phi_limit"))
        else:
            after = mask.copy()
            after[mask] = t >= tf + c["gimbal_safe_after_s"]
            driving = (R["gimbal_cmd"][after] != 0) & ~R["gimbal_brake"][after]
            n = int(np.count_nonzero(driving))
            out.append(("gimbal_safe", n == 0 and np.count_nonzero(after) > 0,
                        "fell at %.3f s; gimbal bridge driving in %d of %d ticks from %.3f s on"
                        % (tf, n, int(np.count_nonzero(after)), tf + c["gimbal_safe_after_s"])))
    if c["wheel_rpm_below"] >= 0:
        w = R["omega_rpm"][mask]
        low = float(np.min(w)) if len(w) else math.nan
        out.append(("wheel_rpm_below", bool(len(w)) and low < c["wheel_rpm_below"],
                    "lowest flywheel speed %.0f rpm (must get below %g)" % (low, c["wheel_rpm_below"])))
    if c["arm_rpm_max"] >= 0:
        bal = np.nonzero(R["state"] == frames.STATES.index("BALANCING"))[0]
        if len(bal) == 0:
            out.append(("arm_rpm_max", False, "never BALANCING"))
        else:
            w = float(R["omega_rpm"][bal[0]])
            out.append(("arm_rpm_max", w <= c["arm_rpm_max"],
                        "BALANCING from %.3f s at %.0f rpm (at most %g)" % (R["t"][bal[0]], w, c["arm_rpm_max"])))
    br = run.bridges
    if c["max_current_a"] >= 0 and br:
        m = br["max_current_a"]
        out.append(("max_current_a", max(m["gimbal"], m["wheel"]) <= c["max_current_a"],
                    "largest winding current gimbal %.2f A, wheel %.2f A (limit %g A)"
                    % (m["gimbal"], m["wheel"], c["max_current_a"])))
    if c["no_floating_inputs"] and br:
        out.append(("no_floating_inputs", br["floating_s"] == 0,
                    "bridge inputs floated (no drive, no pull) for %.4f s" % br["floating_s"]))
    if c["no_current_limit"] and br:
        n = br["current_limit_trips"]
        out.append(("no_current_limit", n["gimbal"] + n["wheel"] == 0,
                    "current limit tripped in %d gimbal, %d wheel steps" % (n["gimbal"], n["wheel"])))
    if c["resume_within_s"] >= 0:
        late = [r for r in run.resumes if r["driving_s"] is None or r["driving_s"] > c["resume_within_s"]]
        out.append(("resume_within_s", bool(run.resumes) and not late,
                    "%d resets, gimbal driven again after %s s (limit %g s)"
                    % (len(run.resumes), [None if r["driving_s"] is None else round(r["driving_s"], 4)
                                          for r in run.resumes], c["resume_within_s"])))
    if c["no_resets"]:
        out.append(("no_resets", run.resets == 0 and not run.dead,
                    "%d MCU resets%s" % (run.resets, ", MCU stopped" if run.dead else "")))
    return out
