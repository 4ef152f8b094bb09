"""Firmware units <-> physical units.

The firmware describes its encoders itself, as parameters
(firmware/logic/param_table.h): the tilt encoder has tilt_cpr counts per
revolution (1800 lines x 4 = 7200 on the scaled cart, 20 per degree); the
gimbal has gimbal_cpr counts per motor revolution times gimbal_gear.  An older
firmware without tilt_cpr is taken to count 7200.  Time: one tick is
1/control_hz.  Encoders.from_params() is the one place that reads them.

Gains: the firmware's law is
    u[duty] = -k_alpha*alpha - c_alpha*alpha_rate + k_phi*phi + k_phidot*phi_rate + m2
with angles in counts and rates in counts/tick, while the paper's is the same
law in N m, rad and rad/s.  With g = rad per gimbal count, t = rad per tilt
count, tau = N m per duty step (motor, H-bridge at zero speed) and f = control_hz:
    k_alpha  = K_alpha * g / tau          c_alpha  = C_fw * g * f / tau
    k_phi    = K_phi * t / tau            k_phidot = K_phidot * t * f / tau
where C_fw = C_alpha - C_m is the damping the firmware must add to what the
motor's own back-EMF already gives (gyrocart.model.motor.motor_damping).
"""

import math
from dataclasses import dataclass

TILT_CPR_FALLBACK = 7200     # firmware before the tilt_cpr parameter: 20 counts/degree
PWM_TOP = 799                 # duty steps for 100 % (docs/protocol.md)
ENCODER_PARAMS = ("tilt_cpr", "gimbal_cpr", "gimbal_gear")


def gimbal_counts_per_rev(params):
    """Counts per gimbal revolution from the firmware's parameters {name: value}."""
    return params.get("gimbal_cpr", 0) * params.get("gimbal_gear", 1)


def gimbal_deg(counts, counts_per_rev):
    return counts * 360.0 / counts_per_rev if counts_per_rev else float("nan")


@dataclass(frozen=True)
class Encoders:
    """Counts per revolution of the tilt and of the gimbal, as the firmware holds them."""

    tilt_cpr: float
    gimbal_cpr: float              # per gimbal revolution: gimbal_cpr x gimbal_gear
    tilt_from_firmware: bool = True

    @classmethod
    def from_params(cls, params):
        """From {name: value} of (some of) ENCODER_PARAMS; tilt_cpr may be missing
        (older firmware: TILT_CPR_FALLBACK, tilt_from_firmware False)."""
        tilt = params.get("tilt_cpr")
        return cls(tilt_cpr=float(tilt or TILT_CPR_FALLBACK),
                   gimbal_cpr=float(gimbal_counts_per_rev(params)),
                   tilt_from_firmware=tilt is not None)

    def tilt_deg(self, counts):
        return counts * 360.0 / self.tilt_cpr

    def gimbal_deg(self, counts):
        return gimbal_deg(counts, self.gimbal_cpr)

    @property
    def rad_per_tilt_count(self):
        return 2 * math.pi / self.tilt_cpr

    @property
    def rad_per_gimbal_count(self):
        return 2 * math.pi / self.gimbal_cpr if self.gimbal_cpr else float("nan")


@dataclass(frozen=True)
class GainScales:
    """The three factors between the paper's SI gains and the firmware's."""

    rad_per_gimbal_count: float
    rad_per_tilt_count: float
    torque_per_duty: float       # N m at the gimbal per PWM duty step, at zero speed
    control_hz: float
    motor_damping: float = 0.0   # C_m, N m s/rad
    k5: float = 0.0              # the gimbal axis's inertia k5 (N m s^2/rad; the observer's model)
    H: float = 0.0               # the wheel's spin momentum I_G33 Omega (N m s; the observer's model)

    def to_firmware(self, K_alpha, C_alpha, K_phi, K_phidot=0.0):
        """SI gains -> {k_alpha, c_alpha, k_phi, k_phidot} in firmware units."""
        g, t, tau, f = (self.rad_per_gimbal_count, self.rad_per_tilt_count,
                        self.torque_per_duty, self.control_hz)
        return {"k_alpha": K_alpha * g / tau,
                "c_alpha": (C_alpha - self.motor_damping) * g * f / tau,
                "k_phi": K_phi * t / tau,
                "k_phidot": K_phidot * t * f / tau}

    @classmethod
    def for_cart(cls, cart, motor, enc=None, control_hz=1000):
        """The scales of a cart file's motor and bridge (model.cart.Cart), with the encoders
        `enc` (Encoders; None: the cart file's own counts per revolution).  `motor` is the
        model's motor module (gyrocart.model.motor): the torque per duty step is its output
        torque at full duty and zero speed over PWM_TOP, C_m its motor damping.  The one
        construction of the SI <-> firmware conversion (the tuner and the HIL's scenario gains).
        k5 and H (at the cart file's wheel speed) are the disturbance observer's model."""
        if enc is None:
            enc = Encoders(tilt_cpr=cart.tilt_cpr, gimbal_cpr=cart.gimbal_cpr)
        torque_full, _ = motor.output_torque(1.0, False, 0.0, cart.gimbal_motor, cart.bridge)
        return cls(rad_per_gimbal_count=enc.rad_per_gimbal_count,
                   rad_per_tilt_count=enc.rad_per_tilt_count,
                   torque_per_duty=torque_full / PWM_TOP, control_hz=control_hz,
                   motor_damping=motor.motor_damping(cart.gimbal_motor, cart.bridge),
                   k5=cart.k["k5"], H=cart.H)

    def compensation_to_firmware(self, coulomb, width, viscous, dither, dither_ticks, observer_hz=0.0,
                                 observer_max=0.0):
        """The friction compensation in SI at the gimbal axis (model.compensation) ->
        {ff_coulomb, ff_width, ff_viscous, dither, dither_ticks, obs_hz, obs_k5, obs_cm, obs_h,
        obs_max} in firmware units: torques in duty steps (N m / tau), the width in gimbal
        counts per tick ((rad/s) / (g f)), the viscous term in duty per count/tick ((N m s/rad)
        g f / tau; no C_m: the motor's own damping is the law's, not the friction's), the half
        period in ticks as it is.  The observer: its bandwidth in Hz as it is, its limit in duty
        steps, and its model of the gimbal axis from these scales' cart: k5 in duty per
        (count/tick^2) (k5 g f^2 / tau), C_m in duty per count/tick (C_m g f / tau), H in duty
        per tilt count/tick (H t f / tau) - the model, whether the observer is on or not."""
        g, t, tau, f = self.rad_per_gimbal_count, self.rad_per_tilt_count, self.torque_per_duty, self.control_hz
        return {"ff_coulomb": coulomb / tau, "ff_width": width / (g * f), "ff_viscous": viscous * g * f / tau,
                "dither": dither / tau, "dither_ticks": dither_ticks,
                "obs_hz": observer_hz, "obs_k5": self.k5 * g * f * f / tau,
                "obs_cm": self.motor_damping * g * f / tau, "obs_h": self.H * t * f / tau,
                "obs_max": observer_max / tau}

    def to_si(self, k_alpha, c_alpha, k_phi, k_phidot=0.0):
        """Firmware gains -> (K_alpha, C_alpha, K_phi, K_phidot) in SI: the inverse."""
        g, t, tau, f = (self.rad_per_gimbal_count, self.rad_per_tilt_count,
                        self.torque_per_duty, self.control_hz)
        return (k_alpha * tau / g, c_alpha * tau / (g * f) + self.motor_damping,
                k_phi * tau / t, k_phidot * tau / (t * f))
