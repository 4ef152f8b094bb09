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


def edges_per_rev(cart):
    """Tachometer edges the firmware counts per wheel revolution (its wheel_count): the tach
    has one channel, one rising edge per line (hil/coupling.py, flywheel.h: wheel_cpr =
    100 on the scaled cart), a quarter of the cart file's x4 counts."""
    return cart.tach_cpr // 4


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
    th = np.asarray(rec["count"], dtype=float) * TWO_PI / edges_per_rev(prior)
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


def pieces(rec):
    """(spin, coast): the index slices of the recording fitted.  spin: from the start to
    the last record of the first run of the drive's duty (later the speed loop may take
    over near wheel_rpm and change it); coast: the records from the one after which the
    duty stays 0 to the end.  None for a piece that is not there."""
    d = np.asarray(rec["duty"])
    on = np.flatnonzero(d > 0)
    if on.size == 0:
        return None, None
    i0 = on[0]
    i1 = i0
    while i1 + 1 < d.size and d[i1 + 1] == d[i0]:
        i1 += 1
    nz = np.flatnonzero(d != 0)
    j = nz[-1] + 1
    spin = slice(0, i1 + 1)
    coast = slice(j, d.size) if d.size - j >= 10 else None
    return spin, coast


def _speed_at(t, c, k, cpr, n=3):
    """Wheel speed (rad/s) at record k from the count's slope over the next n records."""
    x, y = t[k:k + n] * TICK, c[k:k + n] * TWO_PI / cpr
    return float(np.polyfit(x, y, 1)[0]) if x.size >= 2 else 0.0


def fit_flywheel(prior, rec, names=NAMES):
    """Fit to one recording dict(ticks, duty, count[, ms]) (unwrapped tachometer edges, the
    wheel at rest at the first record, then driven at a fixed duty, then coasting): the
    spin-up and the coast-down pieces (pieces()), each with its own count offset (profiled
    out); nuisances: the drive's start within its records, and the speed where the
    coast piece begins.  Starts from linear_start() when it gives one, else from the prior.
    Returns a FitResult with .pieces = [(slice, events, Omega0)]."""
    priors = wheel_values(prior)
    start = linear_start(prior, rec)
    if start is not None:
        priors.update({k: start[k] for k in names})
    t = np.asarray(rec["ticks"], dtype=float)
    meas = np.asarray(rec["count"], dtype=float)
    d = np.asarray(rec["duty"], dtype=float)
    cpr = edges_per_rev(prior)
    spin, coast = pieces(rec)
    if spin is None:
        raise ValueError("the recording has no drive")
    i0 = int(np.flatnonzero(d > 0)[0])
    guess = 0.5 * (t[i0 - 1] + t[i0]) if i0 > 0 else t[0]
    if i0 > 0 and np.all(meas[:i0] == meas[0]):
        guess = _start_from_rest(t, meas, i0, guess)
    W0 = _speed_at(t, meas, coast.start, cpr) if coast is not None else 0.0

    def layout(nu):
        out = [(spin, [(t[0], 0.0), (guess + nu[0], d[i0])], 0.0)]
        if coast is not None:
            out.append((coast, [(t[coast.start], 0.0)], W0 * (1.0 + nu[1])))
        return out

    # the records at rest before the drive are simulated but not fitted: the count's
    # quantization error is the same in all of them (the wheel does not move), half a
    # count from its mean over the moving records on average, and the profiled offset
    # would carry that as a step at the start (a bias of ~1e-4 in I_G33)
    # (the last record at rest is kept: where the count first moves)
    moved = np.flatnonzero(meas[:i0 + 1] != meas[0])
    first = max(int(moved[0]) - 1, 0) if moved.size else i0

    def residuals(v, nu):
        cart = with_wheel(prior, dict(priors, **v))
        res = []
        for p, (sl, ev, w0) in enumerate(layout(nu)):
            r = simulate(cart, t[sl], ev, Omega0=w0) * cpr / TWO_PI - meas[sl]
            if p == 0:
                r = r[first:]
            res.append(r - r.mean())        # the piece's count offset, profiled out
        return np.concatenate(res)

    n_pieces = 2 if coast is not None else 1
    # the robust covariance's blocks lie within a piece (fitting.py)
    segs = np.concatenate([np.zeros(np.arange(meas.size)[spin].size - first, dtype=int)] +
                          ([np.ones(np.arange(meas.size)[coast].size, dtype=int)] if coast else []))
    res = fit(residuals, names, priors, n_nuisance=n_pieces, profiled=n_pieces, segments=segs)
    res.pieces = layout(res.nuisance)
    return res


def fitted_curve(prior, rec, result):
    """The model's count at the fitted values, offset to the recording (nan where no piece
    was fitted)."""
    cart = with_wheel(prior, dict(wheel_values(prior), **result.values))
    t = np.asarray(rec["ticks"], dtype=float)
    meas = np.asarray(rec["count"], dtype=float)
    out = np.full(meas.size, np.nan)
    for sl, ev, w0 in result.pieces:
        m = simulate(cart, t[sl], ev, Omega0=w0) * edges_per_rev(prior) / TWO_PI
        out[sl] = m - (m - meas[sl]).mean()
    return out


def combinations(cart):
    """What the recording depends on (module docstring), SI."""
    wm, br = cart.wheel_motor, cart.bridge
    Rt = wm.R + 2 * br.R_ds_on
    I = cart.I_G33
    return {"a": wm.K_t * br.V_s / (Rt * I), "c": (wm.K_t * wm.K_e / Rt + wm.b_m) / I,
            "b": wm.b_m / I, "f": wm.tau_c / I}
