"""Four ways to keep the gimbal's Coulomb friction from leaving a limit cycle, compared by measurement.

The cart's friction is known only to +-50 %: each method is tuned on the nominal plant (the
setting of its grid with the smallest max(|phi|/0.1 deg, |alpha|/1 deg) from 3 s on), then run
on plants with 0.5x, 1x, 1.5x and 2x the gimbal's Coulomb friction, with the sharper law
omega_c = 0.03 rad/s (at 1x and 2x), and at 2x with the cage's inertia 1.5x or the wheel at
4000 rpm under the compensations' nominal model; all in the model with the quantized sensors
and the firmware's 40 Hz rate filter, from the paper's initial conditions (phi 2, alpha 25 deg):

    feedforward   M += coulomb clamp(rate/width, -1, 1) + viscous rate (compensation.py), the
                  coulomb and viscous parts the nominal N tau_c and N^2 b_m, the width tuned
    dither        M += dither s(k), a square wave of dither_ticks ticks per half period
                  (compensation.py), the amplitude tuned; a second row with the amplitude the
                  describing function asks for at 2x the friction (robust_dither)
    observer      a disturbance observer on the gimbal axis: from the nominal gimbal model
                  k5 alphadd = M - C_m alphadot + H phidot - f, the friction estimate
                  f^ = Q(M - C_m alphadot + H phidot) - k5 Q(s alphadot), Q a first-order low-pass
                  (its bandwidth tuned), added to M; a second row with the fastest Q tried
    integrator    M += -K_i integral(alpha) dt: integral action on alpha, K_i tuned (both signs)

Measured on each plant: max |phi| and |alpha| from 3 s on, the RMS gimbal duty from 3 s on
(the cost), whether it fell, and whether it meets the rest criterion (|phi| < 0.1 deg and
|alpha| < 1 deg from 3 s on).  The method kept is the cheapest (largest RMS duty over the
plants) of those at rest on every plant.  run() is closedloop.run(sensors=True) with a hook
for the add-ons that need more than the rate (the observer, the integrator); with the plain
law and a Compensation it gives closedloop.run's trajectory (tests/gyrocart/model/test_friction_study.py).
"""

import dataclasses
import math

import numpy as np

from . import closedloop
from .compensation import Compensation
from .gains import Gains, as_gains
from .motor import motor_damping
from .sensors import TWO_PI

# the gains the comparison runs with: LQR with the alpha maximum at 10 deg (others default),
# fast enough for the rest criterion without friction (docs/friction.md)
GAINS = Gains(K_alpha=-0.31145, C_alpha=0.048773, K_phi=2.90987)
X0 = (math.radians(2.0), math.radians(25.0), 0.0, 0.0)
RATE_CUTOFF_HZ = 40.0
DURATION, SETTLE = 10.0, 3.0           # s: the run, and the time from which the rest is judged
REST_PHI, REST_ALPHA = 0.1, 1.0        # deg: the rest criterion
# (name, friction scale, omega_c or None for the cart's, other changes of the cart): the last
# two keep the compensations' nominal model but change the cart under them
PLANTS = (("0.5x", 0.5, None, {}), ("1x", 1.0, None, {}), ("1.5x", 1.5, None, {}), ("2x", 2.0, None, {}),
          ("sharp 1x", 1.0, 0.03, {}), ("sharp 2x", 2.0, 0.03, {}),
          ("2x, cage 1.5x", 2.0, None, dict(I_C22=1.5)), ("2x, 4000 rpm", 2.0, None, dict(Omega=0.8)))
QUICK_PLANTS = tuple(p for p in PLANTS if p[0] in ("0.5x", "2x", "sharp 2x", "2x, 4000 rpm"))
# the observer's bandwidth where it is not tuned on the nominal plant: the fastest tried
OBSERVER_FAST_HZ = 160.0
DITHER_TICKS = 10


class Observer:
    """Disturbance observer on the gimbal axis (see the module docstring), bandwidth in Hz."""

    def __init__(self, cart, hz, dt=1e-3):
        self.k5, self.H = cart.k["k5"], cart.H
        self.Cm = motor_damping(cart.gimbal_motor, cart.bridge)
        self.aq = 1.0 - math.exp(-TWO_PI * hz * dt)
        self.ar = 1.0 - math.exp(-TWO_PI * RATE_CUTOFF_HZ * dt)
        self.tau = 1.0 / (TWO_PI * hz)
        self.m = 0.0        # the applied torque through the rate filter (matched to the rates' lag)
        self.q = 0.0        # Q of the model's torque balance
        self.est = 0.0

    def torque(self, k, meas):
        self.m += self.ar * (meas["M_applied"] - self.m)
        g = self.k5 / self.tau
        x = self.m - self.Cm * meas["alphadot"] + self.H * meas["phidot"] + g * meas["alphadot"]
        self.q += self.aq * (x - self.q)
        self.est = self.q - g * meas["alphadot"]
        return self.est


class Integrator:
    """M += -K_i * integral of the measured alpha."""

    def __init__(self, K_i, dt=1e-3):
        self.K_i, self.dt, self.s = K_i, dt, 0.0

    def torque(self, k, meas):
        self.s += meas["alpha"] * self.dt
        return -self.K_i * self.s


class Fixed:
    """A Compensation as an add-on: the firmware's feedforward and dither."""

    def __init__(self, comp):
        self.comp = comp

    def torque(self, k, meas):
        return self.comp.torque(meas["alphadot"], k)


def run(cart, gains, addon=None, x0=X0, duration=DURATION, dt=1e-3, wheel_gain=0.05,
        phi_limit=math.radians(60)):
    """closedloop.run(sensors=True, rate_cutoff_hz=40) with addon.torque(k, meas) added to M_u;
    meas holds the measured phi, alpha, phidot, alphadot and the torque applied the tick before.
    Returns dict(t, X, duty_gimbal, fell)."""
    return closedloop.run(cart, gains, x0, duration, dt=dt, sensors=True, wheel_gain=wheel_gain,
                          phi_limit=phi_limit, rate_cutoff_hz=RATE_CUTOFF_HZ, addon=addon)


def measure(r):
    """max |phi|, |alpha| (deg) and the RMS duty from SETTLE on; fell; at rest."""
    late = r["t"] >= SETTLE
    if r["fell"] is not None:
        return dict(phi=None, alpha=None, rms_duty=None, fell=r["fell"], rest=False)
    mx = np.degrees(np.max(np.abs(r["X"][late, :2]), axis=0))
    d = r["duty_gimbal"][late]
    d = d[np.isfinite(d)]
    rms = float(np.sqrt(np.mean(d * d)))
    return dict(phi=float(mx[0]), alpha=float(mx[1]), rms_duty=rms, fell=None,
                rest=bool(mx[0] < REST_PHI and mx[1] < REST_ALPHA))


def score(m):
    """How far from the rest criterion (1 = on its edge); a fall is worst."""
    if m["fell"] is not None:
        return math.inf
    return max(m["phi"] / REST_PHI, m["alpha"] / REST_ALPHA)


def plant(cart, scale, omega_c=None, changes=None):
    """The cart with its gimbal friction scaled, its width set, and other fields scaled by `changes`."""
    gm = cart.gimbal_motor
    scaled = {k: getattr(cart, k) * v for k, v in (changes or {}).items()}
    return cart.with_(gimbal_motor=dataclasses.replace(gm, tau_c=gm.tau_c * scale,
                                                       omega_c=gm.omega_c if omega_c is None else omega_c),
                      **scaled)


def candidates(cart):
    """{method: [(label, params, factory(cart) -> add-on)]}: each method's tuning grid, from the
    NOMINAL cart's friction (the add-on is built for the plant it runs on only where the
    method measures on it: the observer uses the nominal model's k5, H and C_m, not the friction)."""
    gm = cart.gimbal_motor
    Tc = gm.N * gm.tau_c
    visc = gm.N ** 2 * gm.b_m
    out = {}
    out["feedforward"] = [("width %g rad/s" % w, dict(ff_coulomb=Tc, ff_width=w, ff_viscous=visc),
                           lambda c, w=w: Fixed(Compensation(coulomb=Tc, width=w, viscous=visc)))
                          for w in (0.02, 0.05, 0.1, 0.2)]
    out["dither"] = [("%g N m" % D, dict(dither=D, dither_ticks=DITHER_TICKS),
                      lambda c, D=D: Fixed(Compensation(dither=D, dither_ticks=DITHER_TICKS)))
                     for D in (0.05, 0.1, 0.2)]
    out["observer"] = [("Q %g Hz" % hz, dict(bandwidth_hz=hz), lambda c, hz=hz: Observer(cart, hz))
                       for hz in (10.0, 20.0, 40.0, 80.0, 160.0)]
    ki = abs(GAINS.K_alpha)
    out["integrator"] = [("K_i %+.3g N m/(rad s)" % (sg * ki / T), dict(K_i=sg * ki / T),
                          lambda c, k=sg * ki / T: Integrator(k))
                         for sg in (1.0, -1.0) for T in (1.0, 10.0)]
    return out


def robust_dither(cart, gains=GAINS, worst=2.0, lo=0.0, hi=0.5, step=0.005):
    """The smallest dither (N m, to `step`) for which the describing function predicts no cycle
    on the plant with `worst` times the nominal friction, for both friction widths; bisection
    (more dither only flattens the averaged friction more).  None if even `hi` leaves a cycle."""
    from .describing import predict

    def ok(D):
        comp = Compensation(dither=D, dither_ticks=DITHER_TICKS)
        return all(predict(plant(cart, worst, wc), gains, comp, refine=False)["verdict"] == "none"
                   for wc in (None, 0.03))
    if not ok(hi):
        return None
    while hi - lo > step:
        mid = 0.5 * (lo + hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return round(math.ceil(hi / step) * step, 6)


def study(cart, gains=GAINS, progress=None, plants=PLANTS):
    """Tune each method on the nominal plant, run it on every plant.  Returns a JSON-ready dict.
    progress(done, total, what) is called before each run."""
    cand = candidates(cart)
    # runs: the tuning grids, then each row (none, every method, the DF dither) on every plant
    total = sum(len(g) for g in cand.values()) + (len(cand) + 3) * len(plants)
    done = [0]

    def say(what):
        if progress is not None:
            progress(done[0], total, what)
        done[0] += 1
    rows = [dict(method="none", setting="no compensation", params={}, make=lambda c: None)]
    tuning = {}
    for method, grid in cand.items():
        tried = []
        for label, params, make in grid:
            say("tuning %s: %s" % (method, label))
            m = measure(run(cart, gains, make(cart)))
            tried.append((score(m), m["rms_duty"] if m["rms_duty"] is not None else math.inf, label, params, make, m))
        # the best score on the nominal plant
        best = min(tried, key=lambda x: x[0])
        tuning[method] = dict(rule="the smallest max(|phi|/0.1 deg, |alpha|/1 deg) from 3 s on, nominal plant",
                              chosen=best[2],
                              tried=[dict(setting=x[2], score=x[0] if math.isfinite(x[0]) else None, **x[5])
                                     for x in tried])
        rows.append(dict(method=method, setting=best[2], params=best[3], make=best[4]))
        if method == "dither":
            D = robust_dither(cart, gains)
            if D is not None:
                rows.append(dict(method="dither (2x by DF)", setting="%g N m" % D,
                                 params=dict(dither=D, dither_ticks=DITHER_TICKS),
                                 make=lambda c, D=D: Fixed(Compensation(dither=D, dither_ticks=DITHER_TICKS))))
        if method == "observer":
            hz = OBSERVER_FAST_HZ
            rows.append(dict(method="observer (fast)", setting="Q %g Hz" % hz, params=dict(bandwidth_hz=hz),
                             make=lambda c, hz=hz: Observer(cart, hz)))
    for row in rows:
        row["results"] = {}
        for name, scale, wc, changes in plants:
            say("%s (%s) on %s" % (row["method"], row["setting"], name))
            row["results"][name] = measure(run(plant(cart, scale, wc, changes), gains, row["make"](cart)))
        row["rest_everywhere"] = all(r["rest"] for r in row["results"].values())
        del row["make"]
    kept = [r for r in rows if r["rest_everywhere"]]
    kept = min(kept, key=lambda r: max(x["rms_duty"] for x in r["results"].values())) if kept else None
    return dict(cart=cart.source, gains=as_gains(gains).as_dict(), plants=[p[0] for p in plants],
                criterion="from %g s on |phi| < %g deg, |alpha| < %g deg" % (SETTLE, REST_PHI, REST_ALPHA),
                duration=DURATION, rows=rows, tuning=tuning,
                kept=None if kept is None else dict(method=kept["method"], setting=kept["setting"]))


def table(res):
    """The study as text: one line per method and plant."""
    lines = ["gimbal friction compensation on %s, %s; gains %s" % (
        res["cart"], res["criterion"], ", ".join("%s %g" % kv for kv in res["gains"].items() if kv[1]))]
    lines.append("%-18s %-14s %-9s %8s %8s %9s  %s" % ("method", "setting", "plant", "|phi|", "|alpha|", "RMS duty", "rest"))
    for r in res["rows"]:
        for name, m in r["results"].items():
            if m["fell"] is not None:
                lines.append("%-18s %-14s %-9s %s" % (r["method"], r["setting"], name, "fell at %.2f s" % m["fell"]))
            else:
                lines.append("%-18s %-14s %-9s %8.3f %8.3f %9.4f  %s" % (
                    r["method"], r["setting"], name, m["phi"], m["alpha"], m["rms_duty"], "yes" if m["rest"] else "NO"))
    k = res["kept"]
    lines.append("kept: %s" % ("none meets the criterion on every plant" if k is None else
                                "%s (%s): at rest on every plant, the least RMS duty of those that are" % (
                                    k["method"], k["setting"])))
    return "\n".join(lines)
