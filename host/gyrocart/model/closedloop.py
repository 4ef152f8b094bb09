"""The paper's law through the real actuators: Plant + motor + 1 ms zero-order hold.

What the firmware will do, in SI units: every tick, read the state, command the gimbal
voltage V = (R_t/(N K_t)) (-K_alpha alpha - (C_alpha - C_m) alphadot + K_phi phi
+ K_phidot phidot) (docs/model.md, the gimbal motor), duty = V/V_s clipped to [-1, 1], and hold the wheel at its
speed with a proportional speed loop around the feed-forward duty.  With
`sensors=True` the angles come from the quantized encoders (tilt through its 80 Hz
low-pass and zero-trim offset) and the rates from their first differences, or, with
`rate_cutoff_hz`, from the firmware's rate filter: a first-order low-pass of the per-tick
difference, y += a (x - y) with a = 1 - exp(-2 pi fc dt) (firmware/logic/filter.h).
`comp` (compensation.Compensation) adds the firmware's friction compensation to M_u, driven
by the same gimbal rate estimate the law uses; its tick counter starts at the release; its
disturbance observer (observer_hz > 0) runs on the rate estimates and the torque applied the
tick before, with the firmware's rate filter if rate_cutoff_hz is given (else unfiltered);
its model (k5, C_m, H) is `observer_cart`'s, the cart file the firmware's obs_k5, obs_cm, obs_h
were converted from (None: `cart` itself) - the plant may differ from it.
`addon` (an object with torque(k, meas)) adds a further torque to M_u at tick k, from meas:
the measured phi, alpha, phidot, alphadot and M_applied, the torque applied the tick before
(after the duty clamp) - the hook the friction study's observer and integrator use.
"""

import math

import numpy as np

from .compensation import NONE
from .gains import as_gains
from .motor import duty_for_torque, motor_damping, total_resistance
from .plant import Plant
from .sensors import TWO_PI


def run(cart, gains, x0, duration, dt=1e-3, psidot=None, sigma=None, sensors=False, wheel_gain=0.05,
        phi_limit=math.radians(60), comp=None, rate_cutoff_hz=None, addon=None, observer_cart=None):
    """Returns dict(t, X (phi, alpha, phidot, alphadot, Omega), duty_gimbal, i_gimbal, fell)."""
    G = as_gains(gains)
    gm, wm, br = cart.gimbal_motor, cart.wheel_motor, cart.bridge
    p = Plant(cart, *x0, psidot=psidot, sigma=sigma)
    Cm = motor_damping(gm, br)
    kV = total_resistance(gm, br) / (gm.N * gm.K_t) / br.V_s
    W = cart.Omega
    hold = duty_for_torque(wm.b_m * W + wm.tau_c, W, wm, br)
    n = int(round(duration / dt))
    t = np.arange(n + 1) * dt
    X = np.full((n + 1, 5), np.nan)
    duty = np.full(n + 1, np.nan)
    cur = np.full(n + 1, np.nan)
    X[0] = [p.phi, p.alpha, p.phidot, p.alphadot, p.Omega]
    comp = NONE if comp is None else comp
    obs = comp.observer(cart if observer_cart is None else observer_cart, dt, rate_cutoff_hz if rate_cutoff_hz is not None else 1e9)
    a = None if rate_cutoff_hz is None else 1.0 - math.exp(-2.0 * math.pi * rate_cutoff_hz * dt)
    rates = [0.0, 0.0]
    prev = None
    fell = None
    applied = 0.0
    for i in range(n):
        if sensors:
            nt, ng, _ = p.counts()
            phi_m = nt * TWO_PI / cart.tilt_cpr
            alpha_m = ng * TWO_PI / cart.gimbal_cpr
            if prev is None:
                prev = (phi_m, alpha_m)
            phid_m, alphad_m = (phi_m - prev[0]) / dt, (alpha_m - prev[1]) / dt
            prev = (phi_m, alpha_m)
            if a is not None:
                rates[0] += a * (phid_m - rates[0])
                rates[1] += a * (alphad_m - rates[1])
                phid_m, alphad_m = rates
        else:
            phi_m, alpha_m, phid_m, alphad_m = p.phi, p.alpha, p.phidot, p.alphadot
        M = -G.K_alpha * alpha_m - (G.C_alpha - Cm) * alphad_m + G.K_phi * phi_m + G.K_phidot * phid_m
        if comp.active:
            M += comp.torque(alphad_m, i)
        if obs is not None:
            M += obs.torque(phid_m, alphad_m, applied)
        if addon is not None:
            M += addon.torque(i, dict(phi=phi_m, alpha=alpha_m, phidot=phid_m, alphadot=alphad_m,
                                      M_applied=applied))
        d = max(-1.0, min(1.0, kV * M))
        applied = d / kV
        wd = max(-1.0, min(1.0, hold + wheel_gain * (W - p.Omega)))
        p.step(dt, d, False, wd, False)
        duty[i] = d
        cur[i] = p.i_gimbal
        X[i + 1] = [p.phi, p.alpha, p.phidot, p.alphadot, p.Omega]
        if abs(p.phi) >= phi_limit:
            fell = float(t[i + 1])
            break
    return dict(t=t, X=X, duty_gimbal=duty, i_gimbal=cur, fell=fell)
