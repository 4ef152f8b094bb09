"""A designed gain set checked on the nonlinear plant, and its friction compensation designed.

The linear analysis (linear.py) calls a set "stable" when its poles are in the left half
plane; on the cart the gimbal's Coulomb friction (cart file: tau_c at the motor shaft) can
still leave a stick-slip limit cycle of degrees in alpha.  So every set `design` returns is
run on closedloop.run - the plant with its motors, friction and 1 ms hold, the quantized
encoders and the firmware's rate filter, the compensation added as the firmware adds it -
from the paper's initial conditions (phi0 2 deg, alpha0 25 deg) for 10 s, and its residual
oscillation after 3 s is held against the rest criterion: |phi| < 0.1 deg and
|alpha| < 1 deg from 3 s on, without falling.

The compensation designed with the gains is a square-wave dither (docs/model.md, "Friction
in design", the measurements behind the choice): the smoothed-sign feedforward cannot work
with the firmware's rate estimate (one gimbal count per tick is 0.53 rad/s, the friction
band is 0.05 rad/s at the gimbal), the dither can, whatever the friction's size and shape.
Its half period is DITHER_TICKS; its amplitude the smallest step of a ladder that keeps the
cart at rest on the cart with the file's friction scaled by each of FRICTION_SPAN and with
the sharp friction law - the file's friction known only to +-50 %, and the HIL's 2x.  The
ladder starts at the estimate dither_estimate() (the torque that beats twice the friction
and swings the gimbal's rate by DITHER_SWING in a half period).
"""

import dataclasses
import math

import numpy as np

from .closedloop import run
from .compensation import NONE, Compensation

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


def check(cart, gains, comp=None, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ):
    """The gains (and compensation) on the nonlinear plant with friction and quantized sensors.
    dict(at_rest, fell_at, phi_max_deg, alpha_max_deg, settle_s, verdict, ...)."""
    comp = NONE if comp is None else comp
    r = run(cart, gains, x0(), DURATION_S, psidot=psidot, sensors=True, comp=comp,
            rate_cutoff_hz=rate_cutoff_hz)
    phi_max, alpha_max, settle = residual(r["t"], r["X"], r["fell"])
    at_rest = r["fell"] is None and phi_max < REST_PHI_DEG and alpha_max < REST_ALPHA_DEG
    out = dict(at_rest=bool(at_rest), fell_at=r["fell"], phi_max_deg=phi_max, alpha_max_deg=alpha_max,
               settle_s=settle, from_s=REST_FROM_S, duration_s=DURATION_S, phi0_deg=PHI0_DEG,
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
    # the friction most likely to defeat a small dither first: a failure ends the trial early
    carts = sorted(friction_carts(cart), key=lambda lc: -lc[1].gimbal_motor.tau_c / lc[1].gimbal_motor.omega_c)
    trials = []

    def robust(amp):
        comp = Compensation(dither=float("%.3g" % amp), dither_ticks=DITHER_TICKS)
        if progress:
            progress("dither %.3g N m: checking it on %d frictions" % (comp.dither, len(carts)))
        worst = None
        for label, c in carts:
            r = check(c, gains, comp, psidot, rate_cutoff_hz)
            if not r["at_rest"]:
                worst = (label, r)
                break
            if worst is None or r["alpha_max_deg"] > worst[1]["alpha_max_deg"]:
                worst = (label, r)
        ok = worst[1]["at_rest"]
        trials.append(dict(dither=comp.dither, robust=ok, worst=worst[0], verdict=worst[1]["verdict"]))
        return ok, comp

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
        return best, trials, "the smallest dither on the ladder at rest on every friction tried"
    for _ in range(LADDER_STEPS):  # step up to the first that works
        amp *= LADDER
        ok, comp = robust(amp)
        if ok:
            return comp, trials, "the smallest dither on the ladder at rest on every friction tried"
    return comp, trials, "no dither tried (up to %.3g N m) is at rest on every friction" % comp.dither


def design_and_check(cart, gains, comp=None, psidot=0.0, rate_cutoff_hz=RATE_CUTOFF_HZ, progress=None):
    """The compensation (given, or designed with the gains) and the check of both:
    dict(compensation, designed (bool), trials, check)."""
    designed = comp is None
    trials, note = [], "given"
    if designed:
        comp, trials, note = design_dither(cart, gains, psidot, rate_cutoff_hz, progress)
    if progress:
        progress("checking the set on the nonlinear plant (%g s)" % DURATION_S)
    return dict(compensation=comp.as_dict(), compensation_designed=designed, compensation_note=note,
                dither_trials=trials,
                check=check(cart, gains, comp, psidot, rate_cutoff_hz))
