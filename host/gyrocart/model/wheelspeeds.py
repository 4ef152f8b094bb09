"""The firmware's flywheel speeds (wheel_rpm, wheel_arm, wheel_sag) from the cart file.

The cart file's Omega_rpm is the one source of the flywheel's speed: the gains are designed
for it, the HIL plant spins at it.  The firmware holds three speeds (firmware/logic/
param_table.h, supervisor.h, flywheel.h): its speed loop's set point wheel_rpm, the arming
speed wheel_arm (SPINUP -> READY at or above it; balancing below it is the WHEEL_LOW
warning) and wheel_sag (balancing below wheel_arm - wheel_sag is the WHEEL_SLOW fault).
The rule, for a fixed gain set:

  wheel_rpm  = Omega_rpm, to the whole rpm
  wheel_arm  = ARM_FRACTION x wheel_rpm, down to whole 10 rpm (the firmware's defaults,
               5000 and 4000, follow it) - raised to where the gains are stable if they
               are not at that speed; it must stay at least the supervisor's hysteresis
               (wheel_sag's least value) below wheel_rpm, or the wheel at its set point,
               measured in 9.4 rpm steps, could hang in SPINUP
  wheel_sag  = half the way from wheel_arm down to the speed at which the gains turn
               unstable, in whole 10 rpm, at least the hysteresis (as `design --schedule`
               chooses it for its lowest point): the supervisor stops a cart whose gains
               cannot hold it before it falls, and not one they still hold
"""

import math

from ..errors import UsageError
from .schedule import RPM, stable_speed_range

ARM_FRACTION = 0.8
STEP_RPM = 10
# the supervisor's hysteresis between arming and the WHEEL_SLOW fault (SUP_WHEEL_HYST_RPM),
# which is also wheel_sag's least value in the firmware's table: the callers that have the
# firmware's own description pass its minimum instead
HYSTERESIS_RPM = 100


def rpm_of(cart):
    """The cart file's flywheel speed as the firmware holds it: whole rpm."""
    return int(round(cart.Omega * RPM))


def flywheel_params(cart, gains, psidot=0.0, hysteresis=HYSTERESIS_RPM):
    """dict(wheel_rpm, wheel_arm, wheel_sag, stable_down_to_rpm) for these gains on this cart."""
    wheel_rpm = rpm_of(cart)
    arm = int(ARM_FRACTION * wheel_rpm // STEP_RPM * STEP_RPM)
    ranges = stable_speed_range(cart, gains, 0.0, wheel_rpm + 1.0, psidot)
    top = [r for r in ranges if r[0] <= wheel_rpm <= r[1]]
    if not top:
        raise UsageError("the gains are not stable at the cart file's flywheel speed, %d rpm" % wheel_rpm)
    floor = top[0][0]
    if arm < floor:
        arm = int(math.ceil(floor / STEP_RPM) * STEP_RPM)
    if arm > wheel_rpm - hysteresis:
        raise UsageError("the gains are stable only above %.0f rpm, too close to the cart file's flywheel "
                         "speed %d rpm to arm below it" % (floor, wheel_rpm))
    sag = max(hysteresis, int((arm - floor) / 2 // STEP_RPM * STEP_RPM))
    return dict(wheel_rpm=wheel_rpm, wheel_arm=arm, wheel_sag=sag, stable_down_to_rpm=floor)


def disagreement(cart_rpm, wheel_rpm, wheel_arm, hysteresis=HYSTERESIS_RPM):
    """None, or (parameter, what is wrong) with the firmware's speeds for a cart whose file
    says cart_rpm."""
    if wheel_rpm != int(round(cart_rpm)):
        return "wheel_rpm", ("the firmware's wheel_rpm %d is not the cart file's flywheel speed %g rpm "
                             "(Omega_rpm): set wheel_rpm = %d" % (wheel_rpm, cart_rpm, int(round(cart_rpm))))
    if wheel_arm > wheel_rpm - hysteresis:
        return "wheel_arm", ("wheel_arm %d is not at least %d rpm below wheel_rpm %d: the flywheel would "
                             "never arm (e.g. wheel_arm = %d)" % (wheel_arm, hysteresis, wheel_rpm,
                                                                  int(ARM_FRACTION * wheel_rpm // STEP_RPM * STEP_RPM)))
    return None
