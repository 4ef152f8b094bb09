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

Body: steps of the balance law's trim m2 while the cart balances, +60, 0, -60, 0 duty twice
(relative to the m2 found): each moves the gimbal to a new equilibrium, alpha = m2 / k_alpha
(about 14 degrees on the shipped cart), and the body sways on the way.  Each step is
recorded from just before it for BODY_RECORDS ticks (the transient: the nutation and the
quasi-static lean), then the cart settles for BODY_REST_MS (the slowest closed-loop pole of
the shipped cart is 2.3 /s).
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


BODY_STEPS = (60, 0, -60, 0, 60, 0, -60, 0)    # m2 (duty steps) relative to the value found
BODY_RECORDS = 200     # ticks per step recorded (fewer if the capture's buffer is smaller)
BODY_MIN_RECORDS = 150
BODY_REST_MS = 1500


def body_seconds(steps=BODY_STEPS):
    """Cart time of the body experiment, s."""
    return len(steps) * (BODY_RECORDS + BODY_REST_MS) / 1000.0
