"""Gimbal friction compensation, in SI at the gimbal axis, as the firmware adds it to M_u.

The gearhead's Coulomb friction (cart file: tau_c at the motor shaft, N tau_c at the gimbal)
holds the gimbal still near zero rate, where it must precess slowly to bring the cart to rest,
so a law without compensation ends in a stick-slip limit cycle.  The firmware adds to the law's
output, every tick, before the duty clamp:

    M_c = coulomb * clamp(rate / width, -1, 1)      smoothed sign of the measured rate
        + viscous * rate                            viscous part
        + dither * s(k)                             square wave, s = +1 for dither_ticks ticks,
                                                    then -1 for dither_ticks ticks, ...

rate is the firmware's filtered gimbal rate estimate (the one the law's C_alpha term uses),
k counts control ticks from the start of balancing (s(0) = +1).  All values are at the gimbal
axis in the paper's M_u sense: N m, rad/s, N m s/rad; dither_ticks is a count of 1 ms ticks.

The fourth part is a disturbance observer (firmware/logic/observer.h): with observer_hz > 0
it estimates the torque f the nominal gimbal model k5 alphadd = M - C_m alphadot + H phidot - f
does not explain and adds it, |f^| <= observer_max; k5, C_m and H are the cart's (H at its
wheel speed), so only the bandwidth and the limit are settings.  DisturbanceObserver is its
real-valued recursion in SI, stateful (Compensation.observer builds one for a cart).

Compensation() (all zero) is no compensation.
"""

import math
from dataclasses import asdict, dataclass

OBSERVER_HZ_MAX = 500.0        # the firmware's obs_hz range: f_Q up to half the tick rate


@dataclass(frozen=True)
class Compensation:
    coulomb: float = 0.0       # N m: the smoothed sign's amplitude
    width: float = 0.05        # rad/s: |rate| at which the smoothed sign reaches +-1
    viscous: float = 0.0       # N m s/rad
    dither: float = 0.0        # N m: the square wave's amplitude
    dither_ticks: int = 10     # ticks per half period (10 at 1 kHz: 50 Hz)
    observer_hz: float = 0.0   # Hz: the disturbance observer's bandwidth f_Q (0: off)
    observer_max: float = 0.2  # N m: the limit on its estimate |f^| (a safety bound)

    def __post_init__(self):
        if not self.width > 0:
            raise ValueError("compensation width must be > 0 rad/s, got %r" % (self.width,))
        if int(self.dither_ticks) != self.dither_ticks or self.dither_ticks < 1:
            raise ValueError("dither_ticks must be a whole number >= 1, got %r" % (self.dither_ticks,))
        for name in ("coulomb", "viscous", "dither", "observer_max"):
            if getattr(self, name) < 0:
                raise ValueError("compensation %s must be >= 0, got %r" % (name, getattr(self, name)))
        if not 0 <= self.observer_hz <= OBSERVER_HZ_MAX or int(self.observer_hz) != self.observer_hz:
            raise ValueError("compensation observer_hz must be a whole number of Hz from 0 (off) to %g, got %r"
                             % (OBSERVER_HZ_MAX, self.observer_hz))

    @property
    def active(self):
        """Any of the stateless terms (torque() is not zero)."""
        return bool(self.coulomb or self.viscous or self.dither)

    @property
    def enabled(self):
        """Any part on, the observer included."""
        return self.active or bool(self.observer_hz)

    def observer(self, cart, dt=1e-3, rate_cutoff_hz=40.0):
        """A DisturbanceObserver for `cart` (its k5, C_m, H), or None with observer_hz 0."""
        return DisturbanceObserver(cart, self.observer_hz, self.observer_max, dt, rate_cutoff_hz) \
            if self.observer_hz else None

    def dither_sign(self, k):
        """s(k): +1 on ticks 0 .. dither_ticks-1, -1 on the next dither_ticks, and so on."""
        return 1.0 if (int(k) // int(self.dither_ticks)) % 2 == 0 else -1.0

    def torque(self, rate, k):
        """M_c (N m at the gimbal axis) for the measured gimbal rate (rad/s) at tick k."""
        s = max(-1.0, min(1.0, rate / self.width))
        m = self.coulomb * s + self.viscous * rate
        if self.dither:
            m += self.dither * self.dither_sign(k)
        return m

    def as_dict(self):
        return asdict(self)


class DisturbanceObserver:
    """The firmware's observer (observer.h) in SI, exact arithmetic: each tick

        m  <- m + A (M_applied_prev - m)        A = 1 - exp(-2 pi f_rate dt): the rates' filter
        f^ <- clamp(f^ + a (m - C_m alphadot + H phidot - f^) - G (alphadot - alphadot_prev), +-L)

    a = 1 - exp(-2 pi f_Q dt), G = (1 - a) k5 2 pi f_Q: q <- q + a (m - C_m alphadot + H phidot
    + g alphadot - q), f^ = q - g alphadot with g = k5 / tau, tau = 1 / (2 pi f_Q) (the friction
    study's observer), written for f^.  alphadot, phidot: the filtered rate estimates the law
    uses (rad/s); M_applied_prev: the torque applied the tick before, after the clamp."""

    def __init__(self, cart, hz, limit, dt=1e-3, rate_cutoff_hz=40.0):
        from .motor import motor_damping
        self.k5, self.H = cart.k["k5"], cart.H
        self.Cm = motor_damping(cart.gimbal_motor, cart.bridge)
        self.a = 1.0 - math.exp(-2.0 * math.pi * hz * dt)
        self.A = 1.0 - math.exp(-2.0 * math.pi * rate_cutoff_hz * dt)
        self.G = (1.0 - self.a) * self.k5 * 2.0 * math.pi * hz
        self.limit = limit
        self.m = self.f = self.prev = 0.0

    def torque(self, phidot, alphadot, applied):
        """f^ (N m) of this tick from the filtered rates and the torque applied the tick before."""
        self.m += self.A * (applied - self.m)
        f = self.f + self.a * (self.m - self.Cm * alphadot + self.H * phidot - self.f) \
            - self.G * (alphadot - self.prev)
        self.prev = alphadot
        self.f = max(-self.limit, min(self.limit, f))
        return self.f


NONE = Compensation()
# The firmware's default compensation (param_table.h): the disturbance observer at 160 Hz, its
# estimate limited to 0.2 N m, no dither (dither_ticks 10 kept), no feedforward; the table's
# ff_*, dither* and obs_* defaults are its conversion for the shipped cart file, whose k5, C_m
# and H are the observer's model (tests/gyrocart/hil/test_scenario_files.py checks it).
FIRMWARE_DEFAULT = Compensation(observer_hz=160, observer_max=0.2, dither_ticks=10)
