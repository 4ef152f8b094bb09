"""Fault injection in HIL scenarios (hil/scenarios/faults/*.toml), each with
its expected reaction, checked from the run: the firmware's telemetry (state, latched
fault flags), the bridge outputs per tick, the plant's tilt, resets, and replies.

"Gimbal safe" = the gimbal H-bridge not driving (duty 0 or BRAKE) at the end of every
step from then on.  The firmware samples its inputs once per tick and commits outputs at
the start of the next tick, so a condition that appears at t0 is first seen by the tick
at about t0 + 1 ms and reaches the pins at the tick after: "within one control period"
of the tick that saw it = at most 2 ms from t0 (the step ending at t0 + 2 ms is safe).
A THERMAL FLAG counts only after THERMAL_DEBOUNCE_TICKS ticks low in a row
(firmware/config.h: one low sample is noise), so for it that is t0 + (debounce + 1) ms.
A state seen in telemetry (100 Hz) was reached up to 10 ms earlier."""

import math
from dataclasses import dataclass, field

import numpy as np

from gyrocart.hil import board
from reliability import hilrun

TICK_S = 1.0 / board.clock().control_hz
SLIP_TOL = board.define("TILT_SLIP_TOL", "logic/angles.h")   # counts an index edge may differ by direction of passage
TEL_LAG = 5             # counts: telemetry against the plant at the end of its step (pushed cart)
THERMAL_DEBOUNCE = board.define("THERMAL_DEBOUNCE_TICKS", "config.h")
F = {k: board.define("SUP_F_" + k.upper(), "logic/supervisor.h") for k in (
    "fallen", "gimbal_limit", "thermal_gimbal", "thermal_wheel", "enc_tilt", "enc_gimbal",
    "deadline", "wheel_stall", "wheel_slow", "reset")}
BALANCING, FAULT, SPINUP = 3, 5, 1
E_REFUSED = 9


@dataclass
class FaultResult:
    name: str
    description: str
    injected: str
    expected: str
    checks: list = field(default_factory=list)    # (what, ok, detail)
    observed: str = ""

    @property
    def ok(self):
        return bool(self.checks) and all(ok for _, ok, _ in self.checks)


def _driving(R):
    return (R["gimbal_cmd"] != 0) & ~R["gimbal_brake"].astype(bool)


def _safe_from(R, t):
    """Rows with t1 >= t: (all safe, how many driving, of how many)."""
    m = R["t"] >= t - 1e-9
    d = _driving(R)[m]
    return not d.any() and m.any(), int(np.count_nonzero(d)), int(np.count_nonzero(m))


def _first_tel(res, pred):
    return next(((t, m) for t, m in res.telemetry if pred(m)), (None, None))


def _latched_fault(res, flag, onset, c, name):
    """FAULT with `flag` latched, reported after onset; gimbal safe within 2 ms of onset
    when the flag comes with the onset (latency=True) or else from the report on."""
    t_f, m = _first_tel(res, lambda m: m.state == FAULT)
    c.append(("state FAULT reported", t_f is not None and t_f >= onset,
              "first FAULT telemetry at %s s (onset %.3f s)" % (None if t_f is None else round(t_f, 3), onset)))
    if t_f is None:
        return None
    c.append(("%s latched" % name, bool(m.faults & flag), "faults 0x%04x" % m.faults))
    last = res.telemetry[-1][1]
    c.append(("still latched at the end", last.state == FAULT and bool(last.faults & flag),
              "state %d faults 0x%04x" % (last.state, last.faults)))
    return t_f


def _check(name, res, summary, crit, scn):
    R = res.rows
    c = []
    cut = scn.plant["wheel_supply_at_s"]
    onset = min([f["t"] for f in scn.faults] + [s["t"] for s in scn.serial if s["send"] == "params"] +
                ([cut] if cut >= 0 else []) or [0.0])
    reps = hilrun.replies(res)
    if name in ("thermal_gimbal", "thermal_wheel"):
        safe_s = (THERMAL_DEBOUNCE + 1) * TICK_S
        expected = ("%s flag latched and reported (FAULT), gimbal safe within one control period "
                    "of the debounced flag (%d ms of the flag), no reset" % (name, round(safe_s * 1e3)))
        _latched_fault(res, F[name], onset, c, name)
        ok, n, of = _safe_from(R, onset + safe_s)
        c.append(("gimbal safe from onset + %d ms" % round(safe_s * 1e3), ok, "%d of %d ticks driving" % (n, of)))
        d = _driving(R)[(R["t"] > onset) & (R["t"] < onset + safe_s - 1e-9)]
        observed = "gimbal driving in %d tick(s) after the flag" % int(np.count_nonzero(d))
    elif name in ("tilt_glitch", "tilt_glitches", "gimbal_glitches", "thermal_glitches", "index_glitches"):
        expected = "balance kept: BALANCING throughout, no fault latched, |phi| < 3 deg, no reset"
        after = [(t, m) for t, m in res.telemetry if t >= onset]
        bad = [(round(t, 3), m.state, m.faults) for t, m in after if m.state != BALANCING or m.faults]
        c.append(("BALANCING, no fault, after the glitches", bool(after) and not bad, "%s" % bad[:3]))
        mphi = float(np.degrees(np.max(np.abs(R["phi"][R["t"] >= onset]))))
        c.append(("|phi| < 3 deg", mphi < 3.0, "max |phi| %.2f deg" % mphi))
        observed = "max |phi| %.2f deg after the glitches" % mphi
        if name == "index_glitches":
            # the firmware's tilt (telemetry, counts from its upright) against the plant's.
            # The glitches come with no illegal transition, so no count can have been lost
            # and the firmware keeps the upright it latched (logic/angles.c), to the
            # index's own TILT_SLIP_TOL (telemetry lags the plant by up to TEL_LAG counts
            # here); an edge it took would move it by up to TILT_INDEX_WINDOW
            k = scn.make_cart().tilt_cpr / (2 * math.pi)
            idx = np.minimum(np.searchsorted(R["t"], [t for t, _ in after]), len(R["t"]) - 1)
            off = [m.phi - round(float(R["tilt"][j]) * k) for (_, m), j in zip(after, idx)]
            worst = max((abs(o) for o in off), default=None)
            c.append(("firmware upright within %d counts of the plant's" % (SLIP_TOL + TEL_LAG),
                      worst is not None and worst <= SLIP_TOL + TEL_LAG,
                      "largest difference %s counts" % worst))
            observed += ", firmware tilt within %s counts of the plant's" % worst
        st = [p for _, fr, p in reps if fr.type == 0x82]
        if st:
            observed += ", STATUS encoder_errors %d" % st[-1].encoder_errors
    elif name == "tilt_stuck":
        expected = ("a fault latched and reported (FAULT), gimbal safe from the report on; no dedicated "
                    "stuck-encoder detection exists, so the cart is not expected to stay up")
        t_f = _latched_fault(res, 0xFFFF, onset, c, "a fault")
        if t_f is not None:
            ok, n, of = _safe_from(R, t_f)
            c.append(("gimbal safe from the FAULT report", ok, "%d of %d ticks driving" % (n, of)))
        tel = _first_tel(res, lambda m: m.state == FAULT)[1]
        fell = next((t for t, e in res.events if e == "on the ground"), None)
        observed = "FAULT 0x%04x at %s s after the tilt froze at %.1f s; cart on the ground at %s s" % (
            tel.faults if tel else 0, None if t_f is None else round(t_f, 3), onset,
            None if fell is None else round(fell, 3))
    elif name == "wheel_loss":
        expected = "wheel_slow latched and reported (FAULT), gimbal safe from the report on, no reset"
        t_f = _latched_fault(res, F["wheel_slow"], onset, c, "wheel_slow")
        if t_f is not None:
            ok, n, of = _safe_from(R, t_f)
            c.append(("gimbal safe from the FAULT report", ok, "%d of %d ticks driving" % (n, of)))
        observed = "FAULT %s s after the drive was cut" % (None if t_f is None else round(t_f - onset, 3))
    elif name in ("wheel_stall", "slow_spinup"):
        arm = [p for t, fr, p in reps if fr.type == 0xA0 and t >= -1e-9]
        c.append(("ARM at release refused", bool(arm) and arm[0].status == E_REFUSED,
                  "ARM replies after release: %s" % [(a.status, getattr(a, "state", None)) for a in arm]))
        ok, n, of = _safe_from(R, R["t"][0] if len(R["t"]) else 0.0)
        c.append(("gimbal never driven", ok, "%d of %d ticks driving" % (n, of)))
        ever = any(m.state == BALANCING for _, m in res.telemetry)
        c.append(("never BALANCING", not ever, ""))
        last = res.telemetry[-1][1]
        if name == "wheel_stall":
            expected = "wheel_stall latched and reported (FAULT) within wheel_stall_t, ARM refused, gimbal never driven"
            t_f = _latched_fault(res, F["wheel_stall"], -math.inf, c, "wheel_stall")
            observed = "FAULT 0x%04x at %s s (spin requested at %.2f s)" % (
                last.faults, None if t_f is None else round(t_f, 3), -scn.initial["hold_s"] + 0.1)
        else:
            expected = "stays in SPINUP (never READY), ARM refused, gimbal never driven, no fault"
            c.append(("still SPINUP, no fault", last.state == SPINUP and last.faults == 0,
                      "state %d faults 0x%04x" % (last.state, last.faults)))
            observed = "state %d at the end, rpm %.0f" % (last.state, float(R["omega_rpm"][-1]))
    elif name in ("watchdog", "brownout"):
        # what the hardware behind the reset must do (coupling.BridgeMonitor, fuses.py) is
        # in the scenario's [criteria] (max_current_a, no_floating_inputs, no_current_limit,
        # resume_within_s), checked by results.check_criteria and appended below
        kind, flag, cause = ("watchdog", "WDRF", 0x08) if name == "watchdog" else ("brown-out", "BORF", 0x04)
        cr = scn.criteria
        expected = ("%s reset (%s) while balancing; the firmware resumes BALANCING from its "
                    ".noinit record (rule R4), |phi| < 6 deg, exactly one reset; the flywheel is not "
                    "braked by the reset (no winding current above %g A, no current limit), no bridge "
                    "input floats, the gimbal is driven again within %g ms"
                    % (kind, flag, cr["max_current_a"], 1e3 * cr["resume_within_s"]))
        boots = [p for _, fr, p in reps if fr.type == 0xC1]
        causes = [b.reset_cause for b in boots[1:]]
        c.append(("one %s reset" % kind, res.resets == 1 and causes == [cause],
                  "%d resets, causes %s" % (res.resets, causes)))
        t_r = next((t for t, e in res.events if e == "MCU reset"), None)
        t_b, _ = _first_tel(res, lambda m: m.state == BALANCING) if t_r is None else next(
            ((t, m) for t, m in res.telemetry if t > t_r and m.state == BALANCING), (None, None))
        c.append(("BALANCING again after the reset", t_b is not None,
                  "at %s s (reset at %s s)" % (t_b and round(t_b, 3), t_r and round(t_r, 3))))
        mphi = summary["max_abs_phi_deg"]
        c.append(("|phi| < 6 deg", mphi is not None and mphi < 6.0, "max |phi| %.2f deg" % (mphi or -1)))
        br = summary["bridges"]
        res_t = [r["driving_s"] for r in summary["resumes"]]
        observed = ("reset %s ms after the fault, BALANCING again %s ms after the reset; gimbal "
                    "driven again %s ms after it; wheel current at most %.2f A" % (
                        t_r and round((t_r - onset) * 1000), t_b and t_r and round((t_b - t_r) * 1000),
                        [None if x is None else round(1e3 * x, 1) for x in res_t], br["max_current_a"]["wheel"]))
    else:
        raise KeyError(name)
    # the scenario's own [criteria] (final_state, no_resets, the bridges' ...) count too
    for cname, ok, detail in crit:
        c.append(("scenario: " + cname, ok, detail))
    return expected, c, observed


SCENARIOS = ("thermal_gimbal", "thermal_wheel", "tilt_glitch", "tilt_glitches", "gimbal_glitches",
             "thermal_glitches", "index_glitches", "tilt_stuck", "wheel_loss", "wheel_stall",
             "slow_spinup", "watchdog", "brownout")


def run(name):
    scn = hilrun.fault_scenario(name)
    res, summary, crit = hilrun.run(scn)
    expected, checks, observed = _check(name, res, summary, crit, scn)
    ev = sorted({e for _, e in res.events if e.startswith("fault")})
    ev += ["PARAM_SET %s at t = %g s" % (s["params"], s["t"]) for s in scn.serial if s["send"] == "params"]
    injected = "; ".join(ev) or scn.description
    return FaultResult(name, scn.description, injected, expected, checks, observed)
