"""The one place where the tuner calls the plant model (gyrocart.model, docs/model.md).

When the model is absent from the installed gyrocart, `design` and the
prediction of `step` stop with ModelUnavailable (exit status 20) and say so;
the device side still works.

Used from the model:
    cart.load_cart(path)                      -> Cart (gimbal_motor, bridge, tilt_cpr, gimbal_cpr,
                                                 Omega, psidot, with_(Omega=...))
    design.lqr(cart, maxima, use_phidot, psidot) / design.place(cart, poles, use_phidot, psidot)
                                              -> {"gains": {K_alpha, ...}, "analysis": ...}
    motor.output_torque(duty, brake, omega, motor, bridge) -> (N m, A)
    motor.motor_damping(motor, bridge)        -> C_m, N m s/rad
    linear.is_stable(cart, K_alpha, C_alpha, K_phi, K_phidot, psidot)   the exact Hurwitz test
    linear.poles(cart, gains, psidot), linear.kphi_window(cart, K_alpha, C_alpha, K_phidot, psidot)
    dynamics.make_rhs(cart, gains, M_2=...)   -> f(t, x), x = (phi, alpha, phidot, alphadot)
    designcheck.design_and_check(cart, gains, comp, psidot, rate_cutoff_hz, progress)
                                              -> {"compensation", "check": {"at_rest", "verdict", ...}}
    designcheck.design_on_rungs(cart, gains_for, rungs, comp, psidot, rate_cutoff_hz, progress, defaults)
                                              -> (rung, the same + "comparison" with the defaults)
    designcheck.ALPHA_RUNGS_DEG, compensation.FIRMWARE_DEFAULT
    wheelspeeds.flywheel_params(cart, gains, psidot, hysteresis) -> {wheel_rpm, wheel_arm, wheel_sag}
    comp_args.compensation_from(args), compensation.Compensation, gains.Gains
"""

import math

from ..device.units import GainScales
from .. import exits
from ..errors import GyrocartError

SI_NAMES = ("K_alpha", "C_alpha", "K_phi", "K_phidot")
# Counts per revolution the firmware holds may differ from the cart file's by the
# rounding of gimbal_gear to Q8 (1/256 of 5.9 = 0.07 %): not worth a warning.
ENCODER_RTOL = 2e-3


class ModelUnavailable(GyrocartError):
    """The plant model is not installed, or lacks what the tuner needs."""

    exit_status = exits.NO_MODEL


class UnstableGains(GyrocartError):
    """The gains, as the firmware will hold them, fail the exact stability test."""

    exit_status = exits.UNSTABLE_GAINS


def load():
    """The model's modules as a namespace, or ModelUnavailable."""
    try:
        from ..model import (cart, comp_args, compensation, design, designcheck, dynamics, gains, linear,
                             motor, wheelspeeds)
    except ImportError as exc:
        raise ModelUnavailable("the plant model (gyrocart.model) is not available in this "
                               "installation (%s): design and step predictions need it" % exc) from None
    return type("Model", (), {"cart": cart, "design": design, "dynamics": dynamics,
                              "linear": linear, "motor": motor, "designcheck": designcheck,
                              "wheelspeeds": wheelspeeds, "comp_args": comp_args,
                              "compensation": compensation, "gains": gains})


def gain_scales(model, cart, enc, control_hz):
    """GainScales for this cart file and the firmware's encoders (device.units.Encoders).

    The encoder scales are the firmware's (what its control law counts); the
    torque per duty step is the motor/H-bridge model's output torque at full
    duty and zero speed over PWM_TOP; C_m is the motor's own damping.
    Returns (scales, warnings) - a warning when the cart file disagrees with
    the firmware about an encoder.
    """
    warnings = []
    for what, file_value, fw_value in (("tilt", cart.tilt_cpr, enc.tilt_cpr),
                                       ("gimbal", cart.gimbal_cpr, enc.gimbal_cpr)):
        if abs(file_value - fw_value) > ENCODER_RTOL * fw_value:
            warnings.append("%s encoder: the cart file says %g counts/rev, the firmware %g; "
                            "using the firmware's" % (what, file_value, fw_value))
    return scales_for(cart, enc, control_hz, model.motor), warnings


def scales_for(cart, enc=None, control_hz=1000, motor=None):
    """GainScales of a cart file's motor and bridge, with the encoders `enc`
    (device.units.Encoders; None: the cart file's own counts per revolution):
    GainScales.for_cart with the model's motor (ModelUnavailable without it)."""
    if motor is None:
        motor = load().motor
    return GainScales.for_cart(cart, motor, enc, control_hz)


def design(model, cart, method, maxima=None, poles=None, use_phidot=False, psidot=0.0):
    """SI gains (K_alpha, C_alpha, K_phi, K_phidot) from the model's designer.
    Its errors (no stabilizing design, bad poles) are UsageError (status 2)."""
    if method == "lqr":
        res = model.design.lqr(cart, maxima, use_phidot, psidot)
    else:
        res = model.design.place(cart, poles, use_phidot, psidot)
    g = res["gains"]
    return tuple(float(g.get(n, 0.0)) for n in SI_NAMES), res


def stability(model, cart, si, psidot=0.0):
    """(stable, poles, K_phi window) of the closed loop with SI gains, by the exact test."""
    K_alpha, C_alpha, K_phi, K_phidot = si
    stable = bool(model.linear.is_stable(cart, K_alpha, C_alpha, K_phi, K_phidot, psidot))
    gains = dict(zip(SI_NAMES, si))
    window = model.linear.kphi_window(cart, K_alpha, C_alpha, K_phidot, psidot)
    return stable, list(model.linear.poles(cart, gains, psidot)), window


def cart_at_speed(cart, wheel_rpm):
    """The cart file's cart with the flywheel at a measured speed (the H of the
    running cart, which may differ from the file's nominal speed)."""
    return cart.with_(Omega=wheel_rpm * 2 * math.pi / 60.0)


def predict_step(model, cart, si, m2_torque, x0, t):
    """Model response (phi, alpha in rad) at times t to a constant M_2 from state x0."""
    import numpy as np
    from scipy.integrate import solve_ivp
    gains = dict(zip(SI_NAMES, si))
    f = model.dynamics.make_rhs(cart, gains, M_2=m2_torque)
    sol = solve_ivp(f, (t[0], t[-1]), list(x0), t_eval=t, rtol=1e-8, atol=1e-10)
    if not sol.success:
        raise ModelUnavailable("the model's integration failed: %s" % sol.message)
    return np.asarray(sol.y[0]), np.asarray(sol.y[1])
