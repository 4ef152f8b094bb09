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
Compensation() (all zero) is no compensation.
"""

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Compensation:
    coulomb: float = 0.0       # N m: the smoothed sign's amplitude
    width: float = 0.05        # rad/s: |rate| at which the smoothed sign reaches +-1
    viscous: float = 0.0       # N m s/rad
    dither: float = 0.0        # N m: the square wave's amplitude
    dither_ticks: int = 10     # ticks per half period (10 at 1 kHz: 50 Hz)

    def __post_init__(self):
        if not self.width > 0:
            raise ValueError("compensation width must be > 0 rad/s, got %r" % (self.width,))
        if int(self.dither_ticks) != self.dither_ticks or self.dither_ticks < 1:
            raise ValueError("dither_ticks must be a whole number >= 1, got %r" % (self.dither_ticks,))
        for name in ("coulomb", "viscous", "dither"):
            if getattr(self, name) < 0:
                raise ValueError("compensation %s must be >= 0, got %r" % (name, getattr(self, name)))

    @property
    def active(self):
        return bool(self.coulomb or self.viscous or self.dither)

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


NONE = Compensation()
