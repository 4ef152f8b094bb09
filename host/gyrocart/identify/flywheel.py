"""Experiment (b), the flywheel: a spin-up at a fixed duty, then the coast-down.

With the gimbal at 0 (sin alpha = 0) and the cart held the wheel's equation is
    I Omega' = M_w(duty, Omega)                       (motor.output_torque, N = 1)
I = I_G33 (wheel) + J_m (rotor).  Driven at duty d:
    I Omega' = K_t (V_s d - K_e Omega) / R_t - b_m Omega - tau_c tanh(Omega / omega_c)
and coasting (the bridge open, no current below V_s + 2 V_diode of back-EMF):
    I Omega' = -b_m Omega - tau_c tanh(Omega / omega_c).
The spin-up gives K_t V_s / (R_t I), (K_t K_e / R_t + b_m) / I and tau_c / I; the
coast-down b_m / I and tau_c / I apart from the back-EMF.  Together, with K_t = K_e (SI):
K_e from the ratio of back-EMF damping to torque per duty (K_e / V_s), then R_t I, so with
R from the prior file (an ohmmeter) I, b_m and tau_c.  omega_c (the smoothing of the
Coulomb law near rest, 0.3 rad/s) is not seen at flywheel speeds: it keeps its prior.

The fit simulates the project's Plant over the recorded duty (runs of constant duty
integrated in steps of at most MAX_STEP: the wheel's time constants are seconds) and
compares the tachometer's edge count with the recorded one.
"""

import dataclasses

import numpy as np

from ..model.plant import Plant
from ..model.sensors import TWO_PI
from .fitting import fit
from .pwm import duty_fraction

NAMES = ("I_G33", "K_t", "b_m", "tau_c")
TICK = 1e-3
MAX_STEP = 20e-3
GROUP_RECORDS = 25     # records per group of the cluster-robust covariance (fitting.py)


def wheel_values(cart):
    wm = cart.wheel_motor
    return {"I_G33": cart.I_G33, "K_t": wm.K_t, "b_m": wm.b_m, "tau_c": wm.tau_c}


def with_wheel(cart, v):
    """The cart with the spin inertia I_G33 (wheel + rotor: the wheel's part changes, the
    rotor's J_m stays at its prior), K_t = K_e, b_m and tau_c replaced."""
    wm = cart.wheel_motor
    wm2 = dataclasses.replace(wm, K_t=v["K_t"], K_e=v["K_t"], b_m=v["b_m"], tau_c=v["tau_c"])
    n_rotors = 2 if cart.double else 1
    return cart.with_(wheel_motor=wm2, I_G33_wheel=v["I_G33"] - n_rotors * wm.J_m)


def simulate(cart, ticks, events, Omega0=0.0):
    """The wheel angle (rad) at each recorded tick (increasing), from rest at ticks[0], with
    the duty given by `events` [(tick, duty steps)] (time-ordered, ticks may be fractional:
    each duty holds from its tick to the next event's; duty 0 = the bridge coasts; before
    the first event it coasts)."""
    p = Plant(cart, Omega=Omega0)
    ticks = np.asarray(ticks, dtype=float)
    ev = sorted((float(t), float(duty_fraction(d))) for t, d in events)
    out = np.empty(ticks.size)
    out[0] = p.theta
    now = ticks[0]
    duty = 0.0
    e = 0
    while e < len(ev) and ev[e][0] <= now:
        duty = ev[e][1]
        e += 1
    for k in range(1, ticks.size):
        goal = ticks[k]
        while now < goal:
            nxt = min(goal, ev[e][0]) if e < len(ev) else goal
            span = (nxt - now) * TICK
            if span > 0.0:
                m = max(1, int(np.ceil(span / MAX_STEP - 1e-9)))
                h = span / m
                for _ in range(m):
                    if duty > 0.0:
                        p.step(h, 0.0, False, duty, False)
                    else:
                        p.step(h, 0.0, False, 0.0, True)
                    p.phi = p.tilt = p.phidot = 0.0
                    p.alpha = p.alphadot = 0.0
            now = nxt
            while e < len(ev) and ev[e][0] <= now:
                duty = ev[e][1]
                e += 1
        out[k] = p.theta
    return out


def switch_events(rec):
    """[(tick, duty)] of the recorded duty's changes (the records are `decimate` ticks
    apart and do not show the tick: the fit moves these times, see fit_flywheel).  First
    guesses: a start from rest where the parabola of the first counts after it begins
    (the wheel starts with a constant acceleration); the end of a test of known length
    (rec["ms"]) that long after its start; else halfway between the two records."""
    t = np.asarray(rec["ticks"], dtype=float)
    d = np.asarray(rec["duty"], dtype=float)
    c = np.asarray(rec["count"], dtype=float)
    ev = [(t[0], d[0])]
    for i in range(1, t.size):
        if d[i] != d[i - 1]:
            guess = 0.5 * (t[i - 1] + t[i])
            if d[i - 1] == 0 and d[i] > 0 and np.all(c[:i] == c[0]):
                guess = _start_from_rest(t, c, i, guess)
            elif d[i] == 0 and len(ev) == 2 and rec.get("ms"):
                guess = ev[1][0] + float(rec["ms"])
            ev.append((guess, d[i]))
    return ev


def _start_from_rest(t, c, i, guess, n=6):
    """Where the count's parabola c0 + k (t - t0)^2 over the n records from i begins."""
    y = np.sqrt(np.maximum(c[i:i + n] - c[0], 0.0))
    x = t[i:i + n]
    if y.size < 3 or np.ptp(y) == 0:
        return guess
    slope, icpt = np.polyfit(x, y, 1)
    t0 = -icpt / slope if slope > 0 else guess
    return float(min(max(t0, t[i - 1]), t[i]))


def linear_start(prior, rec, span=10):
    """A starting point for the fit: the speed and acceleration from differences of the
    count (over `span` records), regressed linearly on the driven and the coasting
    equations of the module docstring (tanh taken as 1: the wheel turns).  None if
    the regression is singular (too short a recording)."""
    t = np.asarray(rec["ticks"], dtype=float) * TICK
    th = np.asarray(rec["count"], dtype=float) * TWO_PI / prior.tach_cpr
    d = duty_fraction(rec["duty"])
    i = np.arange(span, t.size - span)
    w = (th[i + span] - th[i - span]) / (t[i + span] - t[i - span])
    w_lo = (th[i] - th[i - span]) / (t[i] - t[i - span])
    w_hi = (th[i + span] - th[i]) / (t[i + span] - t[i])
    acc = (w_hi - w_lo) / (0.5 * (t[i + span] - t[i - span]))
    # keep points whose window holds one duty only, with the wheel turning
    same = np.array([np.all(d[k - span:k + span] == d[k]) for k in i])
    keep = same & (w > 5.0)
    if keep.sum() < 8:
        return None
    driven = d[i] > 0
    X = np.column_stack([np.where(driven, d[i], 0.0), -np.where(driven, w, 0.0),
                         -np.where(driven, 0.0, w), -np.ones(i.size)])[keep]
    coef, *_ = np.linalg.lstsq(X, acc[keep], rcond=None)
    A, B, b, C = coef
    wm, br = prior.wheel_motor, prior.bridge
    Rt = wm.R + 2 * br.R_ds_on
    Ke = (B - b) * br.V_s / A if A > 0 else -1.0
    if not (Ke > 0 and b > 0 and C > 0):
        return None
    I = Ke * br.V_s / (Rt * A)
    return {"I_G33": float(I), "K_t": float(Ke), "b_m": float(b * I), "tau_c": float(C * I)}


def fit_flywheel(prior, rec, names=NAMES):
    """Fit to one recording dict(ticks=..., duty=..., count=...) (unwrapped tachometer
    edges, the wheel at rest at the first record).  Starts from linear_start() when it
    gives one, else from the prior.  Returns a FitResult."""
    priors = wheel_values(prior)
    start = linear_start(prior, rec)
    if start is not None:
        priors.update({k: start[k] for k in names})
    meas = np.asarray(rec["count"], dtype=float)
    cpr = prior.tach_cpr
    ev0 = switch_events(rec)

    def events(nu):
        # nu: how far each recorded change of the duty after the first lies from its
        # guess, in ticks (the records are decimated: they do not show the tick)
        return [ev0[0]] + [(t + dt, d) for (t, d), dt in zip(ev0[1:], nu)]

    def residuals(v, nu):
        cart = with_wheel(prior, dict(priors, **v))
        r = simulate(cart, rec["ticks"], events(nu)) * cpr / TWO_PI - meas
        return r - r.mean()          # the count offset, profiled out

    groups = np.arange(meas.size) // GROUP_RECORDS
    res = fit(residuals, names, priors, n_nuisance=len(ev0) - 1, profiled=1, groups=groups)
    res.events = events(res.nuisance)
    return res


def fitted_curve(prior, rec, result):
    """The model's count at the fitted values, offset to the recording."""
    cart = with_wheel(prior, dict(wheel_values(prior), **result.values))
    model = simulate(cart, rec["ticks"], result.events) * prior.tach_cpr / TWO_PI
    meas = np.asarray(rec["count"], dtype=float)
    return model - (model - meas).mean()


def combinations(cart):
    """What the recording depends on (module docstring), SI."""
    wm, br = cart.wheel_motor, cart.bridge
    Rt = wm.R + 2 * br.R_ds_on
    I = cart.I_G33
    return {"a": wm.K_t * br.V_s / (Rt * I), "c": (wm.K_t * wm.K_e / Rt + wm.b_m) / I,
            "b": wm.b_m / I, "f": wm.tau_c / I}
