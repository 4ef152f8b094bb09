"""A scenario's [gains] (the paper's SI gains) in the firmware's raw parameter units.

The conversion is the host's one SI <-> firmware construction (device.units.GainScales.for_cart:
torque per duty step from the motor/H-bridge model at zero speed, the motor's own damping
C_m taken off C_alpha), with the encoder scales of the cart the plant simulates (its counts
per revolution are what the firmware counts), then each value to the nearest raw step of its
parameter (protocol.params, the one scaling), checked against the parameter's range.
"""

from ..device.units import GainScales
from ..errors import InputFileError
from ..protocol.messages import SCHED_MIN_SPAN_RPM
from ..protocol.params import nearest_raw
from ..protocol.schedule_table import COUNT, point_names, spaced
from . import board

NAMES = {"K_alpha": "k_alpha", "C_alpha": "c_alpha", "K_phi": "k_phi", "K_phidot": "k_phidot"}
CONTROL_HZ = board.clock().control_hz


def to_raw(cart, gains, table, path="<scenario>"):
    """{wire name: raw} for the SI gains {K_alpha, C_alpha, K_phi[, K_phidot]}."""
    from ..model import motor
    scales = GainScales.for_cart(cart, motor, control_hz=CONTROL_HZ)
    fw = scales.to_firmware(gains["K_alpha"], gains["C_alpha"], gains["K_phi"], gains.get("K_phidot", 0.0))
    out = {}
    for name, value in fw.items():
        p = table[name]
        raw = nearest_raw(value, p.q)
        if not p.min <= raw <= p.max:
            key = [k for k, v in NAMES.items() if v == name][0]
            raise InputFileError("%s: gains.%s: %g is %d in firmware units (%s, Q%d), outside [%d, %d]"
                                 % (path, key, gains.get(key, 0.0), raw, name, p.q, p.min, p.max))
        out[name] = raw
    return out


def schedule_to_raw(cart, points, table, path="<scenario>"):
    """{wire name: raw} for a gain schedule [{rpm, K_alpha, C_alpha, K_phi[, K_phidot]}, ...]
    (increasing speeds): point 0 is wheel_arm and k_alpha .., point i sched<i>_rpm and
    sched<i>_k_alpha .., and sched_n.  The limits are the firmware's table's (sched_n's
    and each speed's range) and its rule (protocol.schedule_table), checked here too so
    that a bad file is a one-line error, not a refused set."""
    most = table[COUNT].max
    if len(points) > most:
        raise InputFileError("%s: schedule: at most %d points (the firmware's table), got %d"
                             % (path, most, len(points)))
    out = {COUNT: len(points)}
    prev = None
    for i, pt in enumerate(points):
        rpm = pt["rpm"]
        speed, gain_names = point_names(i)
        lo, hi = table[speed].min, table[speed].max
        if rpm != int(rpm) or not lo <= rpm <= hi:
            raise InputFileError("%s: schedule[%d].rpm: a whole number %d..%d, got %g" % (path, i, lo, hi, rpm))
        if prev is not None and not spaced(prev, rpm):
            raise InputFileError("%s: schedule[%d].rpm: %g is not at least %d rpm above the point before"
                                 % (path, i, rpm, SCHED_MIN_SPAN_RPM))
        prev = rpm
        raw = to_raw(cart, pt, table, "%s: schedule[%d]" % (path, i))
        out[speed] = int(rpm)
        out.update({n: raw[base] for n, base in zip(gain_names, point_names(0)[1])})
    return out


# The friction compensation (model.compensation.Compensation, SI at the gimbal axis) in the
# firmware's parameters (firmware/logic/friction.h, observer.h): field -> wire name.
COMP_NAMES = {"coulomb": "ff_coulomb", "width": "ff_width", "viscous": "ff_viscous",
              "dither": "dither", "dither_ticks": "dither_ticks",
              "observer_hz": "obs_hz", "observer_max": "obs_max"}
# the observer's model of the gimbal axis: from the cart, not from a Compensation field
CART_NAMES = {"obs_k5": "k5 (the gimbal axis inertia)", "obs_cm": "C_m (the gimbal motor's damping)",
              "obs_h": "H (the wheel's momentum at its speed)"}


def _scales(cart):
    from ..model import motor
    return GainScales.for_cart(cart, motor, control_hz=CONTROL_HZ)


def _comp_units(cart):
    """{wire name: firmware units per SI unit} of the Compensation fields: the conversion is
    device.units.GainScales.compensation_to_firmware (linear in each field, so one SI unit
    of each gives its factor), through the same motor/bridge/encoder models as the gains."""
    return _scales(cart).compensation_to_firmware(coulomb=1.0, width=1.0, viscous=1.0, dither=1.0,
                                                  dither_ticks=1.0, observer_hz=1.0, observer_max=1.0)


def compensation_to_raw(cart, comp, table, path="<scenario>"):
    """{wire name: raw} for the SI compensation `comp` (Compensation) on `cart`, each value to
    the nearest raw step of its parameter (the firmware's table), checked against its range:
    device.units.GainScales.compensation_to_firmware, the observer's model (k5, C_m, H) from
    the cart whether the observer is on or not."""
    fw = _scales(cart).compensation_to_firmware(**comp.as_dict())
    field_of = {name: field for field, name in COMP_NAMES.items()}
    out = {}
    for name, value in fw.items():
        p = table[name]
        raw = nearest_raw(value, p.q)
        if not p.min <= raw <= p.max:
            what = ("compensation.%s: %g" % (field_of[name], getattr(comp, field_of[name]))
                    if name in field_of else "the cart's %s for the observer" % CART_NAMES[name])
            raise InputFileError("%s: %s is %d in firmware units (%s, Q%d), outside [%d, %d]"
                                 % (path, what, raw, name, p.q, p.min, p.max))
        out[name] = raw
    return out


def compensation_from_raw(cart, raw, table):
    """The inverse, for display: Compensation (SI) from {wire name: raw} (the fields whose
    parameters `raw` holds; the others keep their defaults)."""
    from ..model.compensation import Compensation
    units = _comp_units(cart)
    si = {field: raw[name] / 2.0 ** table[name].q / units[name] for field, name in COMP_NAMES.items()
          if name in raw}
    for field, name in (("dither_ticks", "dither_ticks"), ("observer_hz", "obs_hz")):
        if name in raw:
            si[field] = int(raw[name])
    return Compensation(**si)
