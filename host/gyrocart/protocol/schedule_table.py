"""The gain schedule as the firmware's parameter table holds it (firmware/logic/param_table.h,
docs/control.md): the one place that names its parameters and states its rule.

Point 0 is (wheel_arm, k_alpha, c_alpha, k_phi, k_phidot), points 1..3 are (schedN_rpm,
schedN_k_alpha, ...); sched_n of them are used.  The firmware refuses (E_BAD_VALUE) a set
whose used speeds do not rise by at least SCHED_MIN_SPAN_RPM from point to point.
"""

from .messages import SCHED_MIN_SPAN_RPM

GAIN_SUFFIX = ("k_alpha", "c_alpha", "k_phi", "k_phidot")
MAX_POINTS = 4          # points the table has (sched_n's maximum)
COUNT = "sched_n"


def point_names(i):
    """(speed parameter, [gain parameters]) of point i."""
    if i == 0:
        return "wheel_arm", list(GAIN_SUFFIX)
    return "sched%d_rpm" % i, ["sched%d_%s" % (i, s) for s in GAIN_SUFFIX]


def spaced(prev_rpm, rpm):
    """True when a point at rpm may follow one at prev_rpm (the firmware's rule)."""
    return rpm - prev_rpm >= SCHED_MIN_SPAN_RPM
