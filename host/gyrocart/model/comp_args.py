"""The friction compensation's command-line options, the same in every command that takes them.

The names are the firmware's parameter names (ff_coulomb, ff_width, ff_viscous, dither,
dither_ticks; the observer's --observer-hz and --observer-max set obs_hz and obs_max, its
model obs_k5, obs_cm, obs_h comes from the cart) and the values are SI at the gimbal axis, as
gyrocart.model.compensation defines them.  None of them given means "not given": the command decides (no compensation,
or the one designed with the gains); any one given makes a Compensation whose other fields
keep their defaults.
"""

import argparse

from ..optvalues import finite, positive
from .compensation import OBSERVER_HZ_MAX, Compensation

FIELDS = (("ff_coulomb", "coulomb"), ("ff_width", "width"), ("ff_viscous", "viscous"),
          ("dither", "dither"), ("dither_ticks", "dither_ticks"), ("observer_hz", "observer_hz"),
          ("observer_max", "observer_max"))


def _non_negative(text):
    v = finite(text)
    if v < 0:
        raise argparse.ArgumentTypeError("must be >= 0: %r" % text)
    return v


def _ticks(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError("not a whole number of ticks: %r" % text) from None
    if not 1 <= v <= 1000:
        raise argparse.ArgumentTypeError("must be 1 to 1000 ticks: %r" % text)
    return v


def _hz(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError("not a whole number of Hz: %r" % text) from None
    if not 0 <= v <= OBSERVER_HZ_MAX:
        raise argparse.ArgumentTypeError("must be 0 (off) to %d Hz: %r" % (OBSERVER_HZ_MAX, text))
    return v


def add_compensation_options(parser):
    g = parser.add_argument_group("friction compensation (SI at the gimbal axis; docs/control.md)")
    g.add_argument("--ff-coulomb", type=_non_negative, metavar="NM",
                   help="Coulomb feedforward: amplitude of the smoothed sign of the gimbal rate, N m")
    g.add_argument("--ff-width", type=positive, metavar="RAD_S",
                   help="gimbal rate at which the smoothed sign reaches +-1, rad/s (default %g)"
                   % Compensation.width)
    g.add_argument("--ff-viscous", type=_non_negative, metavar="NMS",
                   help="viscous feedforward, N m s/rad")
    g.add_argument("--dither", type=_non_negative, metavar="NM", help="square-wave dither amplitude, N m")
    g.add_argument("--dither-ticks", type=_ticks, metavar="N",
                   help="dither half period in control ticks (default %d)" % Compensation.dither_ticks)
    g.add_argument("--observer-hz", type=_hz, metavar="HZ",
                   help="disturbance observer on the gimbal axis: its bandwidth, Hz (0: off); its model "
                   "(k5, C_m, H at the wheel speed) is the cart's")
    g.add_argument("--observer-max", type=_non_negative, metavar="NM",
                   help="limit on the observer's estimate, N m (default %g)" % Compensation.observer_max)
    return g


def compensation_from(args):
    """The Compensation the options ask for, or None if none of them was given."""
    given = {field: getattr(args, opt) for opt, field in FIELDS if getattr(args, opt, None) is not None}
    return Compensation(**given) if given else None
