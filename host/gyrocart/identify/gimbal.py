"""Experiment (a), the gimbal axis: duty pulses with the flywheel stopped and the cart held.

With phi held at 0 and the flywheel at rest every coupling term of the equations of motion
vanishes (dynamics.py: each has phidot, psidot or Omega in it), and the gimbal obeys
    k5 alpha'' = M_u(duty, alpha')             (motor.output_torque)
               = N K_t V_s d / R_t - N^2 (K_t K_e / R_t + b_m) alpha' - N tau_c tanh(N alpha' / omega_c)
R_t = R + 2 R_ds(on).  The recorded angle depends on four combinations only (divide by k5):
    a = N K_t V_s / (R_t k5)        acceleration per unit duty
    c = N^2 (K_t K_e / R_t + b_m) / k5   total viscous damping rate (back-EMF + bearings)
    f = N tau_c / k5                Coulomb deceleration
    w = omega_c / N                 width of the smoothed Coulomb law at the gimbal
The back-EMF fixes the scale: c / a = N K_e / V_s + N b_m R_t / (K_t V_s) is a speed
constant in V s/rad, so with K_t = K_e (SI) and N, R, V_s and b_m taken from the prior
cart file the four unknowns K_t, k5, tau_c, omega_c map one to one onto a, c, f, w.  Since
K_t K_e / R_t is about 300 times b_m on the shipped cart, b_m's prior barely matters
(50 % of b_m moves K_t by 0.2 %); R's does: k5 scales with 1/R_t.  So R (an ohmmeter across
the terminals), N (the gearhead's label) and the encoder's lines are read from the prior
file, as the person measured them.

The fit simulates the project's Plant (model/plant.py) on the prior cart with these four
values replaced, over the duty the firmware applied each tick, and compares the gimbal
angle in encoder counts with the recorded counts (one count offset per segment: where the
encoder stood when the recording began).
"""

import dataclasses

import numpy as np

from ..model.plant import Plant
from ..model.sensors import TWO_PI
from .fitting import fit
from .pwm import duty_fraction

NAMES = ("k5", "K_t", "tau_c", "omega_c")
DT = 1e-3                      # one control tick
DELAY = 1                      # ticks from the tick that decides a duty to the plant step it drives
B_M_PRIOR_REL = 0.5            # b_m is fixed at its prior, taken as known to +-50 % (1 sigma)


def gimbal_values(cart):
    """The prior values of the fitted quantities."""
    gm = cart.gimbal_motor
    return {"k5": cart.k["k5"], "K_t": gm.K_t, "tau_c": gm.tau_c, "omega_c": gm.omega_c}


def with_gimbal(cart, v):
    """The cart with k5 (through I_C22, the other terms of k5 at their priors), K_t = K_e,
    tau_c and omega_c replaced."""
    gm = cart.gimbal_motor
    gm2 = dataclasses.replace(gm, K_t=v["K_t"], K_e=v["K_t"], tau_c=v.get("tau_c", gm.tau_c),
                              omega_c=v.get("omega_c", gm.omega_c))
    I_C22 = v["k5"] - cart.I_G11 - gm.N ** 2 * gm.J_m
    return cart.with_(gimbal_motor=gm2, I_C22=I_C22)


def simulate(cart, duty_steps, delay=DELAY):
    """The gimbal angle (rad) at the start of each tick, from rest at 0, with the
    firmware's duty (PWM steps, signed, law sense) applied `delay` ticks later.
    The cart is held upright and the flywheel at rest (the hand's hold: phi put back)."""
    p = Plant(cart, Omega=0.0)
    d = duty_fraction(duty_steps)
    n = d.size
    out = np.empty(n)
    step = p.step
    for k in range(n):
        out[k] = p.alpha
        j = k - delay
        step(DT, d[j] if j >= 0 else 0.0, False, 0.0, False)
        p.phi = p.tilt = p.phidot = 0.0
    return out


def _counts(cart, alpha):
    return alpha * cart.gimbal_cpr / TWO_PI


def linear_start(prior, segments, delay=DELAY, w=4, v_min=1.0):
    """A starting point for the fit: rate and acceleration of the angle from differences
    over +-w ticks, regressed linearly on  alpha'' = a u - c alpha' - f sign(alpha')
    where the gimbal moves faster than v_min rad/s (tanh taken as +-1) and the duty is the
    same over the window; mapped back as in the module docstring.  None if that fails."""
    rows, acc = [], []
    scale = TWO_PI / prior.gimbal_cpr
    for s in segments:
        th = np.asarray(s["alpha"], dtype=float) * scale
        u = duty_fraction(s["duty"])
        u = np.r_[np.zeros(delay), u[:u.size - delay]] if delay else u
        k = np.arange(2 * w, th.size - 2 * w)
        v = (th[k + w] - th[k - w]) / (2 * w * DT)
        a = (th[k + 2 * w] - 2 * th[k] + th[k - 2 * w]) / ((2 * w * DT) ** 2)
        same = np.array([np.all(u[j - 2 * w:j + 2 * w + 1] == u[j]) for j in k])
        keep = same & (np.abs(v) > v_min)
        rows.append(np.column_stack([u[k], -v, -np.sign(v)])[keep])
        acc.append(a[keep])
    X, y = np.concatenate(rows), np.concatenate(acc)
    if X.shape[0] < 20:
        return None
    (a, c, f), *_ = np.linalg.lstsq(X, y, rcond=None)
    gm, br = prior.gimbal_motor, prior.bridge
    Rt = gm.R + 2 * br.R_ds_on
    S = c * br.V_s / (gm.N * a) if a > 0 else -1.0
    disc = S * S - 4 * gm.b_m * Rt
    if not (S > 0 and disc > 0 and f > 0):
        return None
    Kt = 0.5 * (S + np.sqrt(disc))
    k5 = gm.N * Kt * br.V_s / (Rt * a)
    return {"k5": float(k5), "K_t": float(Kt), "tau_c": float(f * k5 / gm.N), "omega_c": gm.omega_c}


def fit_gimbal(prior, segments, names=NAMES, delay=DELAY):
    """Fit the gimbal values to recorded segments [dict(duty=..., alpha=...)] (counts per
    tick, each segment starting with the gimbal at rest), from linear_start() when it
    gives a start, else from the prior.  Returns a FitResult."""
    priors = gimbal_values(prior)
    start = linear_start(prior, segments, delay)
    if start is not None:
        priors.update(start)
    fixed = dict(priors)
    meas = [np.asarray(s["alpha"], dtype=float) for s in segments]

    def residuals(v, nu):
        return np.concatenate(_segment_residuals(prior, dict(fixed, **v), segments, meas, delay))

    # each segment's count offset (where the encoder stood) is profiled out: its best
    # value for given parameters is the mean difference, so it is subtracted
    groups = np.concatenate([np.full(m.size, i) for i, m in enumerate(meas)])
    res = fit(residuals, names, priors, profiled=len(segments), segments=groups)
    add_b_m_uncertainty(prior, res)
    return res


def add_b_m_uncertainty(prior, res, rel=B_M_PRIOR_REL):
    """The fixed b_m's own uncertainty (rel of its prior) in the sigmas of K_t, k5 and tau_c.
    At fixed a, c, f: K_t is the larger root of K_t^2 - S K_t + b_m R_t = 0, so
    d ln K_t / d b_m = -R_t / (K_t (K_t - b_m R_t / K_t)), and k5 and tau_c scale with K_t."""
    gm, br = prior.gimbal_motor, prior.bridge
    Rt = gm.R + 2 * br.R_ds_on
    Kt = res.values["K_t"]
    dln = Rt / (Kt * abs(Kt - gm.b_m * Rt / Kt)) * rel * gm.b_m
    for k in ("K_t", "k5", "tau_c"):
        if k in res.sigma:
            res.sigma[k] = float(np.hypot(res.sigma[k], dln * abs(res.values[k])))


def _segment_residuals(prior, vals, segments, meas, delay):
    cart = with_gimbal(prior, vals)
    out = []
    for i, s in enumerate(segments):
        r = _counts(cart, simulate(cart, s["duty"], delay)) - meas[i]
        out.append(r - r.mean())
    return out


def fitted_curves(prior, segments, result, delay=DELAY):
    """[(model counts, measured counts)] per segment at the fitted values (for the plot)."""
    meas = [np.asarray(s["alpha"], dtype=float) for s in segments]
    res = _segment_residuals(prior, dict(gimbal_values(prior), **result.values), segments, meas, delay)
    return [(m + r, m) for m, r in zip(meas, res)]


def combinations(cart):
    """The four combinations the recorded angle depends on (module docstring), SI."""
    gm, br = cart.gimbal_motor, cart.bridge
    Rt = gm.R + 2 * br.R_ds_on
    k5 = cart.k["k5"]
    return {"a": gm.N * gm.K_t * br.V_s / (Rt * k5),
            "c": gm.N ** 2 * (gm.K_t * gm.K_e / Rt + gm.b_m) / k5,
            "f": gm.N * gm.tau_c / k5,
            "w": gm.omega_c / gm.N}
