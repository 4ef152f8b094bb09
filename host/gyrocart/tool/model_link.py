"""The one place where the tuner calls the plant model (gyrocart.model).

The model lives in its own package, written in parallel; when it is absent
from the installed gyrocart, `design` and the prediction of `step` stop with
ModelUnavailable (exit status 20) and say so, the device side still works.

Used from the model (its public API as of this writing):
    cart.load_cart(path)                  -> Cart (gimbal_motor, bridge, tilt_cpr, gimbal_cpr)
    motor.output_torque(duty, brake, omega, motor, bridge) -> (N m, A)
    motor.motor_damping(motor, bridge)    -> C_m, N m s/rad
    linear.is_stable(cart, K_alpha, C_alpha, K_phi, K_phidot, psidot)  exact Hurwitz test
    linear.poles(cart, gains, psidot)     -> closed-loop poles
    dynamics.make_rhs(cart, gains, M_2=...) -> f(t, x), x = (phi, alpha, phidot, alphadot)
"""

import math

from ..device.units import PWM_TOP, GainScales, tilt_rad_per_count
from ..errors import GyrocartError


class ModelUnavailable(GyrocartError):
    """The plant model is not installed, or lacks what the tuner needs."""

    exit_status = 20


class UnstableGains(GyrocartError):
    """The gains, as the firmware will hold them, fail the exact stability test."""

    exit_status = 21


def load():
    """The model's modules as a namespace, or ModelUnavailable."""
    try:
        from ..model import cart, dynamics, linear, motor
    except ImportError as exc:
        raise ModelUnavailable("the plant model (gyrocart.model) is not available in this "
                               "installation (%s): design and step predictions need it" % exc) from None
    return type("Model", (), {"cart": cart, "dynamics": dynamics, "linear": linear,
                              "motor": motor})


def gain_scales(model, cart, fw_params, control_hz):
    """GainScales for this cart and firmware.

    The encoder scales come from the firmware's own parameters (what the
    running control law uses): gimbal counts per gimbal revolution are
    gimbal_cpr * gimbal_gear; the tilt is 20 counts per degree.  The torque per
    duty step is the motor/H-bridge model's stall torque at full duty / PWM_TOP.
    Returns (scales, warnings) - a warning when the cart file disagrees.
    """
    warnings = []
    counts_rev = fw_params["gimbal_cpr"] * fw_params.get("gimbal_gear", 1)
    tilt_rev = 360 / math.degrees(tilt_rad_per_count())
    for what, file_value, fw_value in (("gimbal", getattr(cart, "gimbal_cpr", None), counts_rev),
                                       ("tilt", getattr(cart, "tilt_cpr", None), tilt_rev)):
        # A cart file may count encoder lines (x4 in quadrature): both agree.
        if file_value and abs(file_value - fw_value) > 1e-9 and abs(4 * file_value - fw_value) > 1e-9:
            warnings.append("%s encoder: cart file says %s counts/rev, firmware %s" % (
                what, file_value, fw_value))
    torque_full, _ = model.motor.output_torque(1.0, False, 0.0, cart.gimbal_motor, cart.bridge)
    scales = GainScales(rad_per_gimbal_count=2 * math.pi / counts_rev,
                        rad_per_tilt_count=tilt_rad_per_count(),
                        torque_per_duty=torque_full / PWM_TOP, control_hz=control_hz,
                        motor_damping=model.motor.motor_damping(cart.gimbal_motor, cart.bridge))
    return scales, warnings


def stability(model, cart, si, psidot=0.0):
    """(stable, poles) of the closed loop with SI gains (K_alpha, C_alpha, K_phi, K_phidot)."""
    K_alpha, C_alpha, K_phi, K_phidot = si
    stable = bool(model.linear.is_stable(cart, K_alpha, C_alpha, K_phi, K_phidot, psidot))
    gains = {"K_alpha": K_alpha, "C_alpha": C_alpha, "K_phi": K_phi, "K_phidot": K_phidot}
    return stable, list(model.linear.poles(cart, gains, psidot))


def predict_step(model, cart, si, m2_torque, x0, t):
    """Model response (phi, alpha in rad) at times t to a constant M_2 from state x0."""
    import numpy as np
    from scipy.integrate import solve_ivp
    K_alpha, C_alpha, K_phi, K_phidot = si
    gains = {"K_alpha": K_alpha, "C_alpha": C_alpha, "K_phi": K_phi, "K_phidot": K_phidot}
    f = model.dynamics.make_rhs(cart, gains, M_2=m2_torque)
    sol = solve_ivp(f, (t[0], t[-1]), list(x0), t_eval=t, rtol=1e-8, atol=1e-10)
    if not sol.success:
        raise ModelUnavailable("the model's integration failed: %s" % sol.message)
    return np.asarray(sol.y[0]), np.asarray(sol.y[1])
