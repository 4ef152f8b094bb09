"""A designed gain set checked on the nonlinear plant, and its friction compensation designed.

The linear analysis (linear.py) calls a set "stable" when its poles are in the left half
plane; on the cart the gimbal's Coulomb friction (cart file: tau_c at the motor shaft) can
still leave a stick-slip limit cycle of degrees in alpha.  So every set `design` returns is
run on closedloop.run - the plant with its motors, friction and 1 ms hold, the quantized
encoders and the firmware's rate filter, the compensation added as the firmware adds it -
from the paper's initial conditions (phi0 2 deg, alpha0 25 deg) for 10 s, and its residual
oscillation after 3 s is held against the rest criterion: |phi| < 0.1 deg and
|alpha| < 1 deg from 3 s on, without falling.

The compensation designed with the gains (design_compensation; docs/model.md, "Friction in
design") is chosen by measurement among three candidates, each checked on every cart of
friction_carts() - the cart file with its gimbal friction scaled by each of FRICTION_SPAN and
twice it with the sharp friction law: the file's friction known only to +-50 %, and the HIL's
2x:
- the disturbance observer (OBSERVER_HZ, its estimate limited to OBSERVER_MAX, its model the
  cart file's k5, C_m, H), the firmware's default;
- the observer plus the smallest dither on the ladder that brings it to rest on all of them
  (only where the observer alone does not);
- the square-wave dither alone, the smallest on the ladder that does (half period
  DITHER_TICKS; the ladder starts at dither_estimate(): the torque that beats twice the
  friction and swings the gimbal's rate by DITHER_SWING in a half period, and steps by
  LADDER).
Of those at rest on every friction cart the one with the smallest worst-case RMS gimbal duty
is taken (choose(): the cost, winding current and heat; the residual is the rest criterion's
business); if none rests everywhere, the smallest worst-case residual, and the note says so.
The smoothed-sign feedforward is not a candidate: it cannot
work with the firmware's rate estimate (one gimbal count per tick is 0.53 rad/s, the friction
band is 0.05 rad/s at the gimbal).

The designed set is compared with the firmware's defaults (FIRMWARE_GAINS + FIRMWARE_DEFAULT, the
observer carrying the shipped cart's model as the firmware does) on the same friction carts
(at_least_as_well); when the user gives no alpha weight, design_on_rungs() steps the LQR alpha
weight down ALPHA_RUNGS_DEG while the designed set does worse and takes the first rung that does
at least as well (at rest, the tilt encoder one count off holds alpha at K_phi/|K_alpha| times
it: a heavier alpha weight lowers that floor).
"""

import dataclasses
import math

import numpy as np

from .closedloop import run
from .compensation import FIRMWARE_DEFAULT, NONE, Compensation
from .gains import Gains

PHI0_DEG, ALPHA0_DEG = 2.0, 25.0      # the paper's initial conditions
DURATION_S = 10.0
REST_FROM_S = 3.0                     # the rest criterion: from this time on ...
REST_PHI_DEG = 0.1                    # ... |phi| below this
REST_ALPHA_DEG = 1.0                  # ... and |alpha| below this
# The firmware's default rate_cutoff (firmware/logic/param_table.h; a test compares them):
# the gimbal and tilt rates the law and the compensation use are filtered at this corner.
RATE_CUTOFF_HZ = 40.0

DITHER_TICKS = 10                     # half period, 1 ms ticks: 50 Hz, above the 40 Hz rate filter
FRICTION_SPAN = (0.5, 1.0, 2.0)       # the file's gimbal friction times these ...
SHARP_OMEGA_C = 0.03                  # ... and twice it with this sharper law (rad/s at the motor)
DITHER_SWING = 0.5                    # rad/s at the gimbal: the estimate's rate swing per half period
LADDER = 1.25                         # ratio of neighbouring amplitudes tried
LADDER_STEPS = 6                      # at most this many more amplitudes tried
OBSERVER_HZ = 160                     # the disturbance observer's bandwidth (Hz) and ...
OBSERVER_MAX = 0.2                    # ... its estimate's limit (N m): the firmware's defaults
ALPHA_RUNGS_DEG = (10.0, 7.0, 5.0)    # the LQR alpha weights design steps down (docs/model.md)
DEFAULTS_MARGIN_DEG = 0.1             # at least as well: worst residual alpha at most this above the defaults'
# The firmware's default gains in SI on the shipped cart (k_alpha, c_alpha, k_phi of
# firmware/logic/param_table.h through the gains' scales; a test compares them): the LQR set
# with alpha weighted at 10 deg.
FIRMWARE_GAINS = Gains(-0.31145, 0.048773, 2.90987)


def x0():
    return [math.radians(PHI0_DEG), math.radians(ALPHA0_DEG), 0.0, 0.0]


def residual(t, X, fell):
    """max |phi|, max |alpha| (deg) from REST_FROM_S on, and the settle time: the first
    time from which on both stay inside the rest criterion to the end (None if never,
    or if the cart fell)."""
    late = t >= REST_FROM_S
    ok = np.isfinite(X[:, 0])
    phi = np.degrees(np.abs(X[:, 0]))
    alpha = np.degrees(np.abs(X[:, 1]))
    if fell is not None:
        return None, None, None
    phi_max = float(np.max(phi[late & ok]))
    alpha_max = float(np.max(alpha[late & ok]))
    inside = (phi < REST_PHI_DEG) & (alpha < REST_ALPHA_DEG) & ok
    settle = None
    if inside[ok][-1]:
        outside = np.nonzero(~inside[ok])[0]
        settle = float(t[ok][outside[-1] + 1]) if len(outside) else 0.0
    return phi_max, alpha_max, settle


def check(cart, gains, comp=None, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, observer_cart=None):
    """The gains (and compensation) on the nonlinear plant with friction and quantized sensors;
    the disturbance observer's model is observer_cart's (None: cart's own).
    dict(at_rest, fell_at, phi_max_deg, alpha_max_deg, settle_s, rms_duty, verdict, ...);
    rms_duty is the gimbal duty's RMS from REST_FROM_S on (a fraction of full duty: the cost)."""
    comp = NONE if comp is None else comp
    r = run(cart, gains, x0(), DURATION_S, psidot=psidot, sensors=True, comp=comp,
            rate_cutoff_hz=rate_cutoff_hz, observer_cart=observer_cart)
    phi_max, alpha_max, settle = residual(r["t"], r["X"], r["fell"])
    at_rest = r["fell"] is None and phi_max < REST_PHI_DEG and alpha_max < REST_ALPHA_DEG
    rms = None
    if r["fell"] is None:
        d = r["duty_gimbal"][(r["t"] >= REST_FROM_S) & np.isfinite(r["duty_gimbal"])]
        rms = float(np.sqrt(np.mean(d * d)))
    out = dict(at_rest=bool(at_rest), fell_at=r["fell"], phi_max_deg=phi_max, alpha_max_deg=alpha_max,
               settle_s=settle, rms_duty=rms, from_s=REST_FROM_S, duration_s=DURATION_S, phi0_deg=PHI0_DEG,
               alpha0_deg=ALPHA0_DEG, rate_cutoff_hz=rate_cutoff_hz,
               criterion=dict(phi_deg=REST_PHI_DEG, alpha_deg=REST_ALPHA_DEG),
               compensation=comp.as_dict())
    out["verdict"] = verdict(out)
    return out


def verdict(c):
    """One line: AT REST, CYCLES or FALLS, with the residual oscillation."""
    if c["fell_at"] is not None:
        return "FALLS at %.2f s" % c["fell_at"]
    amp = "+-%.2g deg phi, +-%.2g deg alpha after %g s" % (c["phi_max_deg"], c["alpha_max_deg"], c["from_s"])
    if c["at_rest"]:
        return "AT REST: %s (inside %g / %g deg from %.2f s)" % (
            amp, REST_PHI_DEG, REST_ALPHA_DEG, c["settle_s"])
    return "CYCLES: %s (criterion %g / %g deg)" % (amp, REST_PHI_DEG, REST_ALPHA_DEG)


def with_friction(cart, scale, omega_c=None):
    """The cart with its gimbal gearhead's Coulomb friction scaled (and its law's width)."""
    gm = cart.gimbal_motor
    gm = dataclasses.replace(gm, tau_c=gm.tau_c * scale, omega_c=gm.omega_c if omega_c is None else omega_c)
    return cart.with_(gimbal_motor=gm)


def friction_carts(cart):
    """The carts a designed dither must bring to rest: [(label, cart)]."""
    out = [("%gx friction" % s, with_friction(cart, s)) for s in FRICTION_SPAN]
    sharp = min(SHARP_OMEGA_C, cart.gimbal_motor.omega_c)
    out.append(("%gx friction, omega_c %g" % (max(FRICTION_SPAN), sharp),
                with_friction(cart, max(FRICTION_SPAN), sharp)))
    return out


def gimbal_friction(cart):
    """N tau_c: the gearhead's Coulomb friction at the gimbal axis, N m."""
    return cart.gimbal_motor.N * cart.gimbal_motor.tau_c


def dither_estimate(cart, ticks=DITHER_TICKS, dt=1e-3):
    """The ladder's first amplitude (N m): beat the largest friction of the span and, on the
    gimbal's inertia about its axis (k5, the rotor's N^2 J_m included), swing its rate by
    DITHER_SWING within a half period."""
    return max(FRICTION_SPAN) * gimbal_friction(cart) + cart.k["k5"] * DITHER_SWING / (ticks * dt)


def _alpha(r):
    """The residual alpha of a check (deg), inf when it fell."""
    return math.inf if r["fell_at"] is not None else r["alpha_max_deg"]


def on_frictions(carts, gains, comp, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, observer_cart=None,
                 full=True):
    """comp with these gains on every (label, cart) of `carts`: dict(robust (at rest on all),
    worst (the label of the first not at rest, else of the largest residual alpha), verdict
    (its), alpha_max_deg (the largest residual alpha, inf if one falls), rms_duty (the largest
    RMS gimbal duty), results {label: check}).  full=False stops at the first cart not at rest
    (a ladder's trial: the rest is not needed to reject it)."""
    results = {}
    for label, c in carts:
        results[label] = r = check(c, gains, comp, psidot, rate_cutoff_hz, observer_cart)
        if not r["at_rest"] and not full:
            break
    failed = [label for label, r in results.items() if not r["at_rest"]]
    worst = failed[0] if failed else max(results, key=lambda label: _alpha(results[label]))
    duties = [r["rms_duty"] for r in results.values() if r["rms_duty"] is not None]
    return dict(robust=not failed and len(results) == len(carts), worst=worst,
                verdict=results[worst]["verdict"], alpha_max_deg=max(_alpha(r) for r in results.values()),
                rms_duty=max(duties) if duties else None, results=results)


def _ladder(cart, gains, base, psidot, rate_cutoff_hz, progress, what):
    """(Compensation, trials, robust): `base` plus the smallest dither on the ladder that brings
    every cart of friction_carts() to rest with these gains; if none does, the largest tried.
    Each trial's on_frictions() result is under its "result" (complete where it is robust)."""
    # the friction most likely to defeat a small dither first: a failure ends the trial early
    carts = sorted(friction_carts(cart), key=lambda lc: -lc[1].gimbal_motor.tau_c / lc[1].gimbal_motor.omega_c)
    trials = []

    def robust(amp):
        comp = dataclasses.replace(base, dither=float("%.3g" % amp), dither_ticks=DITHER_TICKS)
        if progress:
            progress("%s %.3g N m: checking it on %d frictions" % (what, comp.dither, len(carts)))
        r = on_frictions(carts, gains, comp, psidot, rate_cutoff_hz, full=False)
        trials.append(dict(dither=comp.dither, observer_hz=comp.observer_hz, robust=r["robust"],
                           worst=r["worst"], verdict=r["verdict"], result=r))
        return r["robust"], comp

    amp = dither_estimate(cart)
    ok, comp = robust(amp)
    if ok:                       # step down while it still works
        best = comp
        for _ in range(LADDER_STEPS):
            amp /= LADDER
            ok, comp = robust(amp)
            if not ok:
                break
            best = comp
        return best, trials, True
    for _ in range(LADDER_STEPS):  # step up to the first that works
        amp *= LADDER
        ok, comp = robust(amp)
        if ok:
            return comp, trials, True
    return comp, trials, False


def design_dither(cart, gains, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, progress=None):
    """(Compensation, trials, note): the smallest dither on the ladder that brings every cart
    of friction_carts() to rest with these gains; if none does, the largest tried (the check
    then says how far from rest it is).  No dither when the file has no gimbal friction, or
    when the gains do not come to rest even without friction (a slow pole: a dither cannot
    help, other weights can) - the note says which."""
    if gimbal_friction(cart) <= 0:
        return NONE, [], "no gimbal friction in the cart file: no dither"
    bare = check(with_friction(cart, 0.0), gains, NONE, psidot, rate_cutoff_hz)
    if not bare["at_rest"]:
        return NONE, [], ("without any friction these gains are not at rest either (%s): no dither "
                          "can help; the slow pole must be faster (LQR: a smaller --max-alpha)" % bare["verdict"])
    comp, trials, ok = _ladder(cart, gains, NONE, psidot, rate_cutoff_hz, progress, "dither")
    trials = [{k: v for k, v in t.items() if k != "result"} for t in trials]
    if ok:
        return comp, trials, "the smallest dither on the ladder at rest on every friction tried"
    return comp, trials, "no dither tried (up to %.3g N m) is at rest on every friction" % comp.dither


def brief(c):
    """A check's verdict and numbers (what at_least_as_well needs)."""
    return {k: c[k] for k in ("at_rest", "fell_at", "phi_max_deg", "alpha_max_deg", "rms_duty", "verdict")}


def _candidate(name, comp, r, trials=()):
    """A candidate as the report has it (alpha_max_deg None where one of the carts falls)."""
    alpha = r["alpha_max_deg"] if math.isfinite(r["alpha_max_deg"]) else None
    return dict(name=name, compensation=comp.as_dict(), robust=r["robust"], worst=r["worst"],
                verdict=r["verdict"], alpha_max_deg=alpha, rms_duty=r["rms_duty"],
                frictions={label: c["verdict"] for label, c in r["results"].items()},
                checks={label: brief(c) for label, c in r["results"].items()},
                trials=[{k: v for k, v in t.items() if k != "result"} for t in trials])


def _ladder_candidate(cart, gains, base, psidot, rate_cutoff_hz, progress, what, carts):
    """The ladder's answer on top of `base`, checked on every friction cart (the ladder's own
    checks reused where they are complete)."""
    comp, trials, ok = _ladder(cart, gains, base, psidot, rate_cutoff_hz, progress, what)
    done = [t["result"] for t in trials if t["dither"] == comp.dither and len(t["result"]["results"]) == len(carts)]
    r = done[-1] if done else on_frictions(carts, gains, comp, psidot, rate_cutoff_hz)
    name = "%sdither %.3g N m" % ("observer %d Hz + " % comp.observer_hz if comp.observer_hz else "", comp.dither)
    return _candidate(name, comp, r, trials)


def choose(candidates):
    """(index, note) of the candidate the design rule takes.  Among those at rest on every
    friction cart: the smallest worst-case RMS gimbal duty (the cost: winding current and heat;
    a tie, the smaller residual alpha); if none rests everywhere, the smallest worst-case
    residual alpha."""
    def alpha(i):            # None: one of the carts fell
        a = candidates[i]["alpha_max_deg"]
        return math.inf if a is None else a

    def duty(i):
        d = candidates[i]["rms_duty"]
        return math.inf if d is None else d

    robust = [i for i, c in enumerate(candidates) if c["robust"]]
    if robust:
        pick = min(robust, key=lambda i: (duty(i), alpha(i)))
        c = candidates[pick]
        why = "at rest on every friction tried"
        if len(robust) > 1:
            why += ", the least worst-case RMS gimbal duty (%.3f; residual alpha %.2f deg on %s) of the %d that are" % (
                c["rms_duty"], c["alpha_max_deg"], c["worst"], len(robust))
        return pick, why
    pick = min(range(len(candidates)), key=lambda i: (alpha(i), duty(i)))
    c = candidates[pick]
    return pick, ("NONE of the %d candidates is at rest on every friction tried; this one has the smallest "
                  "worst-case residual alpha (%s on %s)" % (
                      len(candidates), "%.2f deg" % c["alpha_max_deg"] if c["alpha_max_deg"] is not None
                      else "falls", c["worst"]))


def design_compensation(cart, gains, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, progress=None):
    """(Compensation, candidates, note): the friction compensation designed with the gains.
    The candidates, each checked on every cart of friction_carts(): the disturbance observer
    (OBSERVER_HZ, its limit OBSERVER_MAX, its model the cart file's); the observer plus the
    smallest dither on the ladder that brings it to rest on all of them (no dither if the
    observer alone does); the dither alone (the ladder, design_dither).  choose() takes one.
    No compensation when the file has no gimbal friction; when the gains do not come to rest
    even without friction (a slow pole), no dither can help: the observer alone and none are
    the candidates."""
    if gimbal_friction(cart) <= 0:
        return NONE, [], "no gimbal friction in the cart file: no compensation"
    carts = friction_carts(cart)
    observer = Compensation(observer_hz=OBSERVER_HZ, observer_max=OBSERVER_MAX)
    if progress:
        progress("observer %d Hz: checking it on %d frictions" % (observer.observer_hz, len(carts)))
    obs = on_frictions(carts, gains, observer, psidot, rate_cutoff_hz)
    candidates = [_candidate("observer %d Hz" % observer.observer_hz, observer, obs)]
    bare = check(with_friction(cart, 0.0), gains, NONE, psidot, rate_cutoff_hz)
    if not bare["at_rest"]:
        none = on_frictions(carts, gains, NONE, psidot, rate_cutoff_hz)
        candidates.append(_candidate("none", NONE, none))
        pick, note = choose(candidates)
        return (Compensation(**candidates[pick]["compensation"]), candidates,
                note + "; without any friction these gains are not at rest either (%s): no dither can help, "
                "the slow pole must be faster (LQR: a smaller --max-alpha)" % bare["verdict"])
    if not obs["robust"]:
        candidates.append(_ladder_candidate(cart, gains, observer, psidot, rate_cutoff_hz, progress,
                                            "observer + dither", carts))
    candidates.append(_ladder_candidate(cart, gains, NONE, psidot, rate_cutoff_hz, progress, "dither", carts))
    pick, note = choose(candidates)
    return Compensation(**candidates[pick]["compensation"]), candidates, note


def design_and_check(cart, gains, comp=None, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, progress=None):
    """The compensation (given, or designed with the gains: design_compensation) and the check
    of both: dict(compensation, compensation_designed (bool), compensation_note (which and why),
    compensation_candidates (each with its trials), check)."""
    designed = comp is None
    candidates, note = [], "given"
    if designed:
        comp, candidates, note = design_compensation(cart, gains, psidot, rate_cutoff_hz, progress)
    if progress:
        progress("checking the set on the nonlinear plant (%g s)" % DURATION_S)
    return dict(compensation=comp.as_dict(), compensation_designed=designed, compensation_note=note,
                compensation_candidates=candidates,
                check=check(cart, gains, comp, psidot, rate_cutoff_hz))


def at_least_as_well(designed, defaults, margin_deg=DEFAULTS_MARGIN_DEG):
    """(bool, why): does the designed set do at least as well as the defaults?  designed,
    defaults: {label: check} on the same carts.  On every cart: at rest where the defaults are,
    not falling where they do not, and its residual alpha no larger than the defaults' +
    margin_deg (not compared where the defaults fall, nor where it rests and they do not)."""
    worst = None
    for label, d in defaults.items():
        s = designed[label]
        if d["at_rest"] and not s["at_rest"]:
            return False, "not at rest on %s, where the defaults are (%s)" % (label, s["verdict"])
        if d["fell_at"] is None and s["fell_at"] is not None:
            return False, "falls on %s, where the defaults do not (%s)" % (label, s["verdict"])
        if d["fell_at"] is not None or (s["at_rest"] and not d["at_rest"]):
            continue
        excess = s["alpha_max_deg"] - d["alpha_max_deg"]
        if excess > margin_deg:
            return False, "residual alpha %.2f deg on %s, more than the defaults' %.2f + %g deg" % (
                s["alpha_max_deg"], label, d["alpha_max_deg"], margin_deg)
        if worst is None or excess > worst[0]:
            worst = (excess, label, s["alpha_max_deg"], d["alpha_max_deg"])
    if worst is None:
        return True, "at rest wherever the defaults are not (or they fall)"
    return True, "residual alpha within %g deg of the defaults' on every friction (closest: %.2f against %.2f deg, " \
        "on %s)" % (margin_deg, worst[2], worst[3], worst[1])


def defaults_on_frictions(cart, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, defaults=None, progress=None):
    """The firmware's defaults on friction_carts(cart): on_frictions' dict plus gains and
    compensation.  defaults: (Gains, Compensation), None: FIRMWARE_GAINS + FIRMWARE_DEFAULT; the
    observer's model is the shipped cart's, as the firmware's obs_* defaults are."""
    from .cart import load_cart
    G, comp = (FIRMWARE_GAINS, FIRMWARE_DEFAULT) if defaults is None else defaults
    if progress:
        progress("the firmware's defaults: checking them on %d frictions" % len(friction_carts(cart)))
    r = on_frictions(friction_carts(cart), G, comp, psidot, rate_cutoff_hz, observer_cart=load_cart(None))
    return dict(r, gains=G.as_dict(), compensation=comp.as_dict())


def _badness(designed, defaults):
    """How far from at_least_as_well: (carts where the rest or fall condition fails, worst alpha)."""
    n = sum((d["at_rest"] and not designed[k]["at_rest"]) or (d["fell_at"] is None and designed[k]["fell_at"] is not None)
            for k, d in defaults.items())
    return n, max(_alpha(r) for r in designed.values())


def designable(rungs, design_one):
    """{rung: design_one(rung)} for the rungs of the ladder that have a design (an LQR weight
    can have none: design.NoDesign); a single rung, or none designable, raises the error."""
    from .design import NoDesign
    rungs = list(rungs)
    out, first = {}, None
    for rung in rungs:
        try:
            out[rung] = design_one(rung)
        except NoDesign as e:
            if len(rungs) == 1:
                raise
            first = first or e
    if not out:
        raise first
    return out


def design_on_rungs(cart, gains_for, rungs, comp=None, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, progress=None,
                    defaults=None):
    """(rung, result): the designed set on each rung in turn, stopping at the first that does at
    least as well as the firmware's defaults on friction_carts(cart) (at_least_as_well); if none
    does, the best (the fewest carts where the defaults rest and it does not, then the smallest
    worst residual alpha), and the result says so.  rungs: the LQR alpha weights (deg) to try,
    or one None for gains not laddered; gains_for(rung) -> Gains.  comp: the compensation given
    (None: designed with each rung's gains, design_compensation).  result: design_and_check's
    dict for the rung taken, plus "comparison": dict(laddered, rungs [each: alpha_deg, gains,
    compensation, note, robust, alpha_max_deg, rms_duty, at_least_as_well, why], taken (index),
    stopped (why), defaults (their on_frictions summary))."""
    rungs = list(rungs)
    dflt = defaults_on_frictions(cart, psidot, rate_cutoff_hz, defaults, progress)
    dflt_checks = {label: brief(c) for label, c in dflt["results"].items()}
    carts = friction_carts(cart)
    tried = []
    for k, rung in enumerate(rungs):
        what = "LQR alpha weight %g deg" % rung if rung is not None else "the gains"
        if progress:
            progress("%s (%d of %d): designing the compensation and checking it against the firmware's defaults"
                     % (what, k + 1, len(rungs)))
        G = gains_for(rung)
        cands, note = [], "given"
        if comp is None:
            c, cands, note = design_compensation(cart, G, psidot, rate_cutoff_hz, progress)
        else:
            c = comp
        done = [x["checks"] for x in cands if x["compensation"] == c.as_dict()]
        checks = done[0] if done else {label: brief(r) for label, r in
                                       on_frictions(carts, G, c, psidot, rate_cutoff_hz)["results"].items()}
        ok, why = at_least_as_well(checks, dflt_checks)
        tried.append(dict(alpha_deg=rung, gains=G.as_dict(), compensation=c.as_dict(), note=note, candidates=cands,
                          checks=checks, robust=all(r["at_rest"] for r in checks.values()),
                          alpha_max_deg=_finite(max(_alpha(r) for r in checks.values())),
                          rms_duty=max((r["rms_duty"] for r in checks.values() if r["rms_duty"] is not None),
                                       default=None), at_least_as_well=ok, why=why))
        if ok:
            break
    if tried[-1]["at_least_as_well"]:
        taken = len(tried) - 1
        stopped = ("%s does at least as well as the firmware's defaults" % _rung_name(tried[-1])
                   + ("" if taken == 0 else " (the heavier weights before it do not)"))
    else:
        taken = min(range(len(tried)), key=lambda i: _badness(tried[i]["checks"], dflt_checks))
        stopped = ("NONE of the %d rungs tried does at least as well as the firmware's defaults; %s is the "
                   "closest (%s)" % (len(tried), _rung_name(tried[taken]), tried[taken]["why"])
                   if len(tried) > 1 else "%s does NOT do as well as the firmware's defaults (%s)" % (
                       _rung_name(tried[0]), tried[0]["why"]))
    t = tried[taken]
    G, c = Gains(**t["gains"]), Compensation(**t["compensation"])
    if progress:
        progress("checking the set on the nonlinear plant (%g s)" % DURATION_S)
    res = dict(compensation=c.as_dict(), compensation_designed=comp is None, compensation_note=t["note"],
               compensation_candidates=t["candidates"], check=check(cart, G, c, psidot, rate_cutoff_hz))
    res["comparison"] = dict(
        laddered=len(rungs) > 1, taken=taken, stopped=stopped, margin_deg=DEFAULTS_MARGIN_DEG,
        rungs=[{k: v for k, v in x.items() if k not in ("candidates", "checks")} for x in tried],
        defaults=dict(gains=dflt["gains"], compensation=dflt["compensation"], robust=dflt["robust"],
                      alpha_max_deg=_finite(dflt["alpha_max_deg"]), rms_duty=dflt["rms_duty"], checks=dflt_checks))
    return rungs[taken], res


def _finite(x):
    return x if math.isfinite(x) else None


def _rung_name(t):
    return "alpha weight %g deg" % t["alpha_deg"] if t["alpha_deg"] is not None else "the set"


def comparison_lines(res):
    """The report of design_on_rungs' comparison with the firmware's defaults: rungs and why it stopped."""
    cmp_ = res.get("comparison")
    if not cmp_:
        return []
    d = cmp_["defaults"]
    lines = ["against the firmware's defaults (%s; %s) on the same frictions: %s; worst residual alpha %s, "
             "RMS duty up to %s" % (
                 ", ".join("%s %.5g" % kv for kv in d["gains"].items() if kv[0] != "K_phidot" or kv[1]),
                 compensation_text(d["compensation"]),
                 "at rest on every friction" if d["robust"] else "NOT at rest on every friction",
                 "%.2f deg" % d["alpha_max_deg"] if d["alpha_max_deg"] is not None else "falls",
                 "%.3f" % d["rms_duty"] if d["rms_duty"] is not None else "-")]
    for i, t in enumerate(cmp_["rungs"]):
        lines.append("  %s %s: %s, %s; %s: %s" % (
            "*" if i == cmp_["taken"] else "-", _rung_name(t), compensation_text(t["compensation"]),
            "at rest on every friction" if t["robust"] else "NOT at rest on every friction",
            "at least as well" if t["at_least_as_well"] else "worse", t["why"]))
    lines.append("  %s" % cmp_["stopped"])
    return lines


def compensation_text(c):
    """One phrase for a Compensation's dict: its parts that are on, or "none"."""
    parts = []
    if c["observer_hz"]:
        parts.append("disturbance observer %d Hz (estimate limited to %.3g N m)" % (c["observer_hz"],
                                                                                   c["observer_max"]))
    if c["dither"]:
        parts.append("dither %.3g N m, half period %d ticks" % (c["dither"], c["dither_ticks"]))
    if c["coulomb"]:
        parts.append("Coulomb feedforward %.3g N m over %.3g rad/s" % (c["coulomb"], c["width"]))
    if c["viscous"]:
        parts.append("viscous feedforward %.3g N m s/rad" % c["viscous"])
    return " + ".join(parts) or "none"


def compensation_lines(res):
    """The report of design_and_check's compensation: which, why, and the candidates tried."""
    how = ("designed with the gains: %s" % res["compensation_note"]) if res["compensation_designed"] else "given"
    lines = ["friction compensation: %s (%s)" % (compensation_text(res["compensation"]), how)]
    for c in res.get("compensation_candidates") or ():
        alpha = "%.2f deg" % c["alpha_max_deg"] if c["alpha_max_deg"] is not None else "falls"
        lines.append("  candidate %s: %s; worst residual alpha %s (%s), RMS duty up to %s" % (
            c["name"], "at rest on every friction" if c["robust"] else "NOT at rest on " + c["worst"],
            alpha, c["worst"], "%.3f" % c["rms_duty"] if c["rms_duty"] is not None else "-"))
        if c["trials"]:
            lines.append("    ladder: %s" % ", ".join(
                "%.3g N m %s" % (t["dither"], "at rest" if t["robust"] else "not on " + t["worst"])
                for t in c["trials"]))
    return lines
