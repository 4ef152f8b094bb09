"""What the experiments send: the gimbal's pulse sequence and the flywheel's test.

Gimbal: MOTOR_TEST pulses (|duty| <= 200 steps, <= 1000 ms: firmware/logic/motortest.h),
each recorded on its own from rest: the pulse, then SETTLE_MS braked while the gimbal
stops.  Four amplitudes from full test duty down to about twice the shipped cart's Coulomb
friction (~16 steps), each in the order +, -, -, + so that the gimbal ends where it began;
the shorter pulses at high duty show the inertia and the torque per duty, the long ones at
low duty the damping (the gimbal reaches its terminal speed) and the friction (which is then
a large part of the torque).  On the shipped cart each pulse moves the gimbal 15-25 degrees.

Flywheel: one WHEEL_TEST: the wheel driven at a fixed duty for SPIN_S (about three of the
shipped wheel's electrical time constants, 1.7 s), then coasting for COAST_S while the
recording goes on.
"""

GIMBAL_PULSES = ((200, 30), (120, 50), (60, 110), (35, 220))    # (duty steps, ms)
ORDER = (1, -1, -1, 1)
SETTLE_MS = 250
REST_MS = 100          # the gimbal still (no count change) for this long before a pulse

WHEEL_DUTY = 500       # steps of 799; the test refuses more than wheel_duty
SPIN_S = 5.0
COAST_S = 15.0
WHEEL_DECIMATE = 20    # one record per 20 ticks: the tachometer's edges per record stay well below 2^15


def gimbal_pulses(scale=1.0):
    """[(duty, ms)] in the order they run; `scale` shortens every pulse (a cart that
    swings too far gets a second run with the pulses shortened)."""
    out = []
    for duty, ms in GIMBAL_PULSES:
        for sign in ORDER:
            out.append((sign * duty, max(5, int(round(ms * scale)))))
    return out


def gimbal_seconds(scale=1.0):
    """Cart time of the gimbal experiment (pulses, settling, rest), s."""
    return sum(ms + SETTLE_MS + REST_MS for _, ms in gimbal_pulses(scale)) / 1000.0
