"""Scenario files (hil/scenarios/*.toml): what the simulated cart does in one HIL run.

Every key is listed in SCHEMA below with its type; an unknown key, a missing required
key, a value of the wrong type or out of range, or a cart file that does not exist is a
one-line InputFileError naming the file and the key.  docs/sim.md documents each key.

Units in scenario files are those a person sets up a cart in: degrees, seconds,
newtons, metres, kilograms, rpm.  load_scenario() converts them to SI (radians) in
the returned Scenario; nothing else in the HIL reads the TOML.
"""

import math
import os
from dataclasses import dataclass, field

from ..errors import InputFileError
from ..tomlfile import read_toml
from .faults import INJECTORS

# key -> (kind, default); default REQUIRED means the key must be given.
REQUIRED = object()
_NUM, _POS, _NONNEG, _INT, _STR, _BOOL, _TABLE = "number", "positive number", \
    "non-negative number", "integer", "string", "boolean", "table"
_WHOLE = "whole number"                  # an integer, also written 2.0 (read as int)
SEED_MAX = 2 ** 63 - 1                   # the noise generator takes 0 .. this

TOP = {
    "name": (_STR, REQUIRED),
    "description": (_STR, ""),
    "cart": (_STR, "default"),
    "configuration": (_STR, "cart"),     # "cart" (as in the cart file), "single", "double"
    "duration": (_POS, REQUIRED),        # s of scenario time after release
    "seed": (_INT, 0),
}
SECTIONS = {
    "initial": {
        "phi_deg": (_NUM, REQUIRED),
        "alpha_deg": (_NUM, REQUIRED),
        "phidot_dps": (_NUM, 0.0),
        "alphadot_dps": (_NUM, 0.0),
        "flywheel": (_STR, "at_speed"),  # "at_speed" or "rest"
        "flywheel_rpm": (_NONNEG, -1.0),  # at_speed: this speed (default: the cart file's)
        "hold_s": (_NONNEG, 0.2),        # the cart is held at the initial pose this long before release
    },
    "firmware": {
        "params": (_TABLE, {}),          # wire name -> raw value (the firmware ELF's table, fwparams)
        "spin": (_BOOL, True),           # send ARM at the start of the hold: INIT -> SPINUP (app.c)
        "arm": (_BOOL, True),            # send ARM at arm_at: READY -> BALANCING
        "arm_at": (_NUM, 0.0),           # s of scenario time (negative: during the hold)
        "telemetry_hz": (_INT, 100),     # TELEM_RATE sent at boot; 0 = none
    },
    "track": {
        "turn_radius_m": (_NUM, 0.0),    # 0 = straight; > 0 turns left
        "wheelbase_m": (_NONNEG, 0.3),
        "speed_mps": (_NUM, 0.0),
        "incline_deg": (_NUM, 0.0),
    },
    "load": {
        "mass_kg": (_NONNEG, 0.0),
        "y_m": (_NUM, 0.0),              # sideways offset in the body frame (docs/model.md: y_l)
        "z_m": (_NUM, 0.0),              # height above the wheelbase line
    },
    "noise": {
        "tilt_counts": (_NONNEG, 0.0),   # std dev of the tilt encoder position noise (x4 counts)
        "gimbal_counts": (_NONNEG, 0.0),
        # each edge displaced by its own uniform draw within +- this (pushes.EdgeJitter): the
        # encoders' in x4 counts (below 0.5), the tachometer's in pulses (below 0.25), so
        # that the edges keep their order
        "tilt_edge_counts": (_NONNEG, 0.0),
        "gimbal_edge_counts": (_NONNEG, 0.0),
        "tach_edge_pulses": (_NONNEG, 0.0),
    },
    "plant": {
        "ground_deg": (_POS, 30.0),      # the cart lies on the ground at this |phi|
        # the flywheel motor's supply sags (coupling.wheel_supply_scale): from
        # wheel_supply_at_s (s of scenario time; < 0: never) it falls linearly over
        # wheel_supply_ramp_s to wheel_supply_to times the cart file's V_s
        "wheel_supply_at_s": (_NUM, -1.0),
        "wheel_supply_ramp_s": (_NONNEG, 0.0),
        "wheel_supply_to": (_NONNEG, 1.0),
    },
    "wiring": {                          # deliberate wiring mistakes (bring-up tests, coupling.Wiring)
        "reverse_tilt_encoder": (_BOOL, False),
        "reverse_gimbal_encoder": (_BOOL, False),
        "reverse_gimbal_motor": (_BOOL, False),
        "reverse_flywheel_motor": (_BOOL, False),
    },
    "criteria": {
        "final_state": (_STR, "balancing"),   # "balancing", "fallen" or "any"
        "settle_within_s": (_NONNEG, -1.0),   # |phi| <= settle_tol_deg from then on; < 0: not checked
        "settle_tol_deg": (_POS, 0.5),
        "max_phi_deg": (_POS, 1e9),
        "max_alpha_deg": (_POS, 1e9),
        # at rest: from rest_after_s on (s after release; < 0: not checked) |phi| < rest_phi_deg
        # and |alpha| < rest_alpha_deg; cycle_phi_deg > 0 asks the opposite, that max |phi|
        # from then on is at least this (a scenario that must show a limit cycle)
        "rest_after_s": (_NUM, -1.0),
        "rest_phi_deg": (_POS, 0.1),
        "rest_alpha_deg": (_POS, 1.0),
        "cycle_phi_deg": (_NONNEG, 0.0),
        "gimbal_safe_after_s": (_NONNEG, 0.05),  # fallen: gimbal bridge not driving within this
        "no_resets": (_BOOL, True),
        "wheel_rpm_below": (_NUM, -1.0),      # the flywheel must get below this (rpm) after release; < 0: not checked
        "arm_rpm_max": (_NUM, -1.0),          # BALANCING must start with the flywheel at most this fast; < 0: not checked
        # the bridges (coupling.BridgeMonitor), from the start of the run (boot included):
        "max_current_a": (_NUM, -1.0),        # no winding current above this (A); < 0: not checked
        "no_floating_inputs": (_BOOL, True),  # no bridge input ever floats (undriven, no pull in board.h)
        "no_current_limit": (_BOOL, False),   # the LMD18201 current limit never trips
        "resume_within_s": (_NUM, -1.0),      # after each MCU reset the gimbal is driven again within this; < 0: not checked
    },
}
# [gains]: the paper's SI gains, converted to the firmware's k_alpha ... (hil/gains.py)
GAINS = {
    "K_alpha": (_NUM, REQUIRED),      # N m/rad
    "C_alpha": (_NUM, REQUIRED),      # N m s/rad
    "K_phi": (_NUM, REQUIRED),        # N m/rad
    "K_phidot": (_NUM, 0.0),          # N m s/rad
}
# [compensation]: the gimbal friction compensation in SI (model.compensation.Compensation,
# its fields and defaults: a field not given is the Compensation default, so an empty
# [compensation] is none), converted to ff_coulomb .. dither_ticks and obs_hz .. obs_max
# (hil/gains.py compensation_to_raw; the observer's model from the cart file).  Without the
# section the firmware's own defaults hold.
COMPENSATION = {
    "coulomb": (_NONNEG, 0.0),        # N m at the gimbal axis
    "width": (_POS, 0.05),            # rad/s
    "viscous": (_NONNEG, 0.0),        # N m s/rad
    "dither": (_NONNEG, 0.0),         # N m
    "dither_ticks": (_WHOLE, 10),     # ticks per half period
    "observer_hz": (_NONNEG, 0.0),    # Hz, the disturbance observer's bandwidth (0: off)
    "observer_max": (_NONNEG, 0.2),   # N m, the limit on its estimate
}
# [cart_override]: values of the cart file replaced for the simulated plant only, as
# [cart_override.SECTION] KEY = value (a key the cart file has; the cart's own checks
# apply).  The firmware's [gains] and [compensation] are still converted with the cart
# file as written: the design, not the plant (a plant whose friction differs from the
# design's is what a robustness scenario is about).
# [[schedule]]: a gain schedule on flywheel speed in SI (hil/gains.py schedule_to_raw):
# point 0 becomes wheel_arm and k_alpha .., the others sched1_rpm .., sched_n follows
SCHEDULE = {
    "rpm": (_POS, REQUIRED),
    "K_alpha": (_NUM, REQUIRED),
    "C_alpha": (_NUM, REQUIRED),
    "K_phi": (_NUM, REQUIRED),
    "K_phidot": (_NUM, 0.0),
}
ARRAYS = {
    "disturbance": {              # force pulses F_d
        "t": (_NONNEG, REQUIRED),
        "duration": (_POS, REQUIRED),
        "force_n": (_NUM, REQUIRED),
    },
    "fault": {
        "t": (_NONNEG, REQUIRED),
        "duration": (_NONNEG, 0.0),     # 0 = until the end
        "kind": (_STR, REQUIRED),       # a kind in faults.INJECTORS
        "counts": (_WHOLE, 0),          # encoder_jump: size of the jump, whole counts
        "period_s": (_NONNEG, 0.0),     # glitch kinds: one glitch every period_s (0: a single one)
    },
    "serial": {                   # protocol requests sent at scenario times
        "t": (_NUM, REQUIRED),
        "send": (_STR, REQUIRED),       # SENDS
        "params": (_TABLE, {}),         # send = "params": name -> raw value; "get": the names
    },
}
# Scenario keys that become a cart file's value (Scenario.make_cart): checked against
# the cart's physical ranges (model/cart.py RANGES), the one table of them.
CART_KEYS = {"load.mass_kg": "load.m_L", "load.y_m": "load.y_l", "load.z_m": "load.z_l",
             "track.speed_mps": "track.speed", "track.turn_radius_m": "track.r",
             "track.wheelbase_m": "track.d_w", "initial.flywheel_rpm": "wheel.Omega_rpm"}
SENDS = ("arm", "disarm", "clear_fault", "params", "get", "save", "load", "defaults", "status", "hello")
FINAL_STATES = ("balancing", "fallen", "any")


@dataclass
class Scenario:
    path: str
    name: str
    description: str
    cart_path: str          # resolved path of the cart file
    configuration: str
    duration: float
    seed: int
    initial: dict
    firmware: dict
    track: dict
    load: dict
    noise: dict
    plant: dict
    criteria: dict
    wiring: dict = field(default_factory=dict)
    disturbances: list = field(default_factory=list)
    faults: list = field(default_factory=list)
    serial: list = field(default_factory=list)
    cart_override: dict = field(default_factory=dict)

    def make_cart(self):
        """The cart of this scenario: the cart file with [cart_override], track, load and
        configuration applied."""
        cart = plant_cart(self.cart_path, self.cart_override, self.path)
        ch = {}
        if self.configuration != "cart":
            ch["configuration"] = self.configuration
        tr = self.track
        if tr["turn_radius_m"]:
            ch.update(r=tr["turn_radius_m"], d_w=tr["wheelbase_m"])
        if tr["speed_mps"]:
            ch["speed"] = tr["speed_mps"]
        if tr["incline_deg"]:
            ch["gamma"] = math.radians(tr["incline_deg"])
        ld = self.load
        if ld["mass_kg"]:
            ch.update(m_L=ld["mass_kg"], x_l=0.0, y_l=ld["y_m"], z_l=ld["z_m"])
        return cart.with_(**ch) if ch else cart

    def with_(self, **changes):
        import dataclasses
        return dataclasses.replace(self, **changes)


def plant_cart(cart_path, override, path="<scenario>"):
    """The cart file `cart_path` with the values of `override` ({section: {key: value}})
    replaced; errors are one line naming the scenario's key or the cart's check."""
    from ..model.cart import load_cart, parse_cart
    from ..tomlfile import read_toml
    if not override:
        return load_cart(cart_path)
    doc = read_toml(cart_path, "cart file")
    for sec, table in override.items():
        key = "cart_override.%s" % sec
        if not isinstance(table, dict):
            _fail(path, key, "must be a table [%s] of the cart file's keys" % key)
        if not isinstance(doc.get(sec), dict):
            _fail(path, key, "the cart file has no section [%s]" % sec)
        for k, v in table.items():
            if k not in doc[sec]:
                _fail(path, "%s.%s" % (key, k), "the cart file has no key %s in [%s]" % (k, sec))
            if isinstance(v, bool) or not isinstance(v, (int, float, str)) or \
                    isinstance(v, str) != isinstance(doc[sec][k], str):
                _fail(path, "%s.%s" % (key, k), "must be a %s like the cart file's, got %r"
                      % ("string" if isinstance(doc[sec][k], str) else "number", v))
        doc[sec] = dict(doc[sec], **table)
    return parse_cart(doc, "%s: cart_override on %s" % (path, cart_path))


def _fail(path, key, msg):
    raise InputFileError("%s: %s: %s" % (path, key, msg))


def _value(path, key, v, kind):
    if kind == _STR:
        if not isinstance(v, str):
            _fail(path, key, "must be a string, got %r" % (v,))
        return v
    if kind == _BOOL:
        if not isinstance(v, bool):
            _fail(path, key, "must be true or false, got %r" % (v,))
        return v
    if kind == _TABLE:
        if not isinstance(v, dict):
            _fail(path, key, "must be a table, got %r" % (v,))
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        _fail(path, key, "must be a number, got %r" % (v,))
    if kind == _INT:
        if not isinstance(v, int):
            _fail(path, key, "must be a whole number, got %r" % (v,))
        return v
    v = float(v)
    if not math.isfinite(v):
        _fail(path, key, "must be finite, got %r" % v)
    if kind == _WHOLE:
        if v != int(v):
            _fail(path, key, "must be a whole number, got %g" % v)
        return int(v)
    if kind == _POS and v <= 0:
        _fail(path, key, "must be positive, got %g" % v)
    if kind == _NONNEG and v < 0:
        _fail(path, key, "must not be negative, got %g" % v)
    return v


def _fields(path, prefix, table, spec):
    for k in table:
        if k not in spec:
            _fail(path, prefix + k, "unknown key")
    out = {}
    for k, (kind, default) in spec.items():
        if k in table:
            out[k] = _value(path, prefix + k, table[k], kind)
        elif default is REQUIRED:
            _fail(path, prefix + k, "missing key")
        else:
            out[k] = default
    return out


def seed_problem(seed):
    """None, or what is wrong with `seed` as the noise seed (also for `sim --seed`)."""
    if not 0 <= seed <= SEED_MAX:
        return "must be 0 .. 2^63-1, got %d" % seed
    return None


def _choice(path, key, v, allowed):
    if v not in allowed:
        _fail(path, key, "must be one of %s, got %r" % (", ".join(map(repr, allowed)), v))


def _check_params(path, key, params, table):
    for name, raw in params.items():
        k = "%s.%s" % (key, name)
        if name not in table:
            _fail(path, k, "no such firmware parameter (firmware/logic/param_table.h)")
        if isinstance(raw, bool) or not isinstance(raw, int):
            _fail(path, k, "must be a whole number (the raw value), got %r" % (raw,))
        p = table[name]
        if not p.min <= raw <= p.max:
            _fail(path, k, "raw value %d outside [%d, %d]" % (raw, p.min, p.max))


def _check_speeds(path, params, cart_path, table):
    """The firmware's flywheel speeds (the scenario's, else the ELF's defaults) against the cart
    file's Omega_rpm, the one source of the speed (model.wheelspeeds: wheel_rpm is it, and
    wheel_arm at least the supervisor's hysteresis - wheel_sag's least value - below it)."""
    from ..model.cart import load_cart
    from ..model.wheelspeeds import disagreement
    if not all(n in table for n in ("wheel_rpm", "wheel_arm", "wheel_sag")):
        return
    speed = {n: params.get(n, table[n].default) for n in ("wheel_rpm", "wheel_arm")}
    cart_rpm = load_cart(cart_path).Omega * 30.0 / math.pi
    problem = disagreement(cart_rpm, speed["wheel_rpm"], speed["wheel_arm"], table["wheel_sag"].min)
    if problem:
        _fail(path, "firmware.params.%s" % problem[0], problem[1])


def parse_scenario(doc, path, param_table):
    """Build a Scenario from a parsed TOML document; relative cart paths are relative to `path`."""
    for k in doc:
        if k not in TOP and k not in SECTIONS and k not in ARRAYS and \
                k not in ("gains", "schedule", "compensation", "cart_override"):
            _fail(path, k, "unknown key")
    gains = None
    if "gains" in doc:
        if not isinstance(doc["gains"], dict):
            _fail(path, "gains", "must be a table [gains]")
        gains = _fields(path, "gains.", doc["gains"], GAINS)
    comp = None
    if "compensation" in doc:
        if not isinstance(doc["compensation"], dict):
            _fail(path, "compensation", "must be a table [compensation]")
        from ..model.compensation import Compensation
        fields_ = _fields(path, "compensation.", doc["compensation"], COMPENSATION)
        try:
            comp = Compensation(**fields_)
        except ValueError as exc:
            _fail(path, "compensation", str(exc))
    override = doc.get("cart_override", {})
    if not isinstance(override, dict):
        _fail(path, "cart_override", "must be a table [cart_override]")
    schedule = None
    if "schedule" in doc:
        items = doc["schedule"]
        if not isinstance(items, list) or not items or not all(isinstance(x, dict) for x in items):
            _fail(path, "schedule", "must be a non-empty array of tables [[schedule]]")
        if gains is not None:
            _fail(path, "schedule", "give [gains] or [[schedule]], not both (point 0 is the gains)")
        schedule = [_fields(path, "schedule[%d]." % i, x, SCHEDULE) for i, x in enumerate(items)]
    top = _fields(path, "", {k: v for k, v in doc.items() if k in TOP}, TOP)
    _choice(path, "configuration", top["configuration"], ("cart", "single", "double"))
    if seed_problem(top["seed"]):
        _fail(path, "seed", seed_problem(top["seed"]))
    sec = {}
    for name, spec in SECTIONS.items():
        t = doc.get(name, {})
        if not isinstance(t, dict):
            _fail(path, name, "must be a table [%s]" % name)
        sec[name] = _fields(path, name + ".", t, spec)
    arrays = {}
    for name, spec in ARRAYS.items():
        items = doc.get(name, [])
        if not isinstance(items, list) or not all(isinstance(x, dict) for x in items):
            _fail(path, name, "must be an array of tables [[%s]]" % name)
        arrays[name] = [_fields(path, "%s[%d]." % (name, i), x, spec) for i, x in enumerate(items)]

    _choice(path, "initial.flywheel", sec["initial"]["flywheel"], ("at_speed", "rest"))
    _choice(path, "criteria.final_state", sec["criteria"]["final_state"], FINAL_STATES)
    _check_params(path, "firmware.params", sec["firmware"]["params"], param_table)
    if not 0 <= sec["firmware"]["telemetry_hz"] <= 200:
        _fail(path, "firmware.telemetry_hz", "must be 0..200, got %d" % sec["firmware"]["telemetry_hz"])
    for i, f in enumerate(arrays["fault"]):
        # the kinds the fault injectors registered (one class per kind, as a simulator's
        # fault parameters), asked at load time: a kind registered later is one too
        _choice(path, "fault[%d].kind" % i, f["kind"], tuple(INJECTORS))
    for i, s in enumerate(arrays["serial"]):
        _choice(path, "serial[%d].send" % i, s["send"], SENDS)
        if s["send"] in ("params", "get"):
            if not s["params"]:
                _fail(path, "serial[%d].params" % i, "send = \"%s\" needs a params table" % s["send"])
            if s["send"] == "params":
                _check_params(path, "serial[%d].params" % i, s["params"], param_table)
            else:
                for name in s["params"]:
                    if name not in param_table:
                        _fail(path, "serial[%d].params.%s" % (i, name), "no such firmware parameter")
        elif s["params"]:
            _fail(path, "serial[%d].params" % i, "only for send = \"params\" or \"get\"")
    if sec["firmware"]["spin"] and sec["initial"]["hold_s"] < 0.15:
        _fail(path, "initial.hold_s", "must be at least 0.15 s: the flywheel is started 0.1 s "
              "into the hold (or set firmware.spin = false)")
    from .pushes import max_width
    for key, per, unit in (("tilt_edge_counts", 1, "count"), ("gimbal_edge_counts", 1, "count"),
                           ("tach_edge_pulses", 2, "pulse")):
        if not sec["noise"][key] < max_width(per):
            _fail(path, "noise." + key, "must be below %g (a fraction of a %s: the edges keep their "
                  "order), got %g" % (max_width(per), unit, sec["noise"][key]))
    if sec["plant"]["wheel_supply_to"] > 1.0:
        _fail(path, "plant.wheel_supply_to", "a sag: at most 1 (the cart file's supply), got %g"
              % sec["plant"]["wheel_supply_to"])
    from ..model.cart import RANGES
    for key, cart_key in CART_KEYS.items():
        s, k = key.split(".")
        lo, hi, unit = RANGES[cart_key]
        v = sec[s][k]
        if not lo <= v <= hi and not (key == "initial.flywheel_rpm" and v == -1.0):
            _fail(path, key, "%g %s is outside the range a cart can have, %g .. %g" % (v, unit, lo, hi))
    ini, ground = sec["initial"], sec["plant"]["ground_deg"]
    if abs(ini["phi_deg"]) > ground:
        _fail(path, "initial.phi_deg", "%g deg is beyond the ground (plant.ground_deg = %g): "
              "the cart cannot start there" % (ini["phi_deg"], ground))
    if abs(ini["alpha_deg"]) > 180:
        _fail(path, "initial.alpha_deg", "must be -180 .. 180 deg, got %g" % ini["alpha_deg"])
    if ground >= 90:
        _fail(path, "plant.ground_deg", "must be less than 90 deg, got %g" % ground)
    tr = sec["track"]
    if not abs(tr["incline_deg"]) < 90:
        _fail(path, "track.incline_deg", "an incline is less than vertical: -90 .. 90 deg, got %g"
              % tr["incline_deg"])
    if tr["turn_radius_m"] and tr["incline_deg"]:
        _fail(path, "track.incline_deg", "an incline is modelled on straight track only (paper)")
    if tr["turn_radius_m"] and tr["wheelbase_m"] >= 2 * abs(tr["turn_radius_m"]):
        _fail(path, "track.wheelbase_m", "does not fit the turn radius")

    # the cart file: "default" is the shipped scaled cart
    cart = top["cart"]
    if cart == "default":
        from ..model.cart import SCALED_CART
        cart_path = SCALED_CART
    else:
        cart_path = cart if os.path.isabs(cart) else os.path.join(os.path.dirname(os.path.abspath(path)), cart)
        if not os.path.isfile(cart_path):
            _fail(path, "cart", "no such cart file: %s" % cart_path)
    fwsec = sec["firmware"]
    if gains is not None:
        from . import gains as G
        both = sorted(set(G.NAMES.values()) & set(fwsec["params"]))
        if both:
            _fail(path, "firmware.params.%s" % both[0], "given twice: also by [gains]")
        from ..model.cart import load_cart
        fwsec = dict(fwsec, params=dict(fwsec["params"], **G.to_raw(load_cart(cart_path), gains,
                                                                    param_table, path)))
    if schedule is not None:
        from . import gains as G
        from ..model.cart import load_cart
        conv = G.schedule_to_raw(load_cart(cart_path), schedule, param_table, path)
        both = sorted(set(conv) & set(fwsec["params"]))
        if both:
            _fail(path, "firmware.params.%s" % both[0], "given twice: also by [[schedule]]")
        fwsec = dict(fwsec, params=dict(fwsec["params"], **conv))
    if comp is not None:
        from . import gains as G
        from ..model.cart import load_cart
        conv = G.compensation_to_raw(load_cart(cart_path), comp, param_table, path)
        both = sorted(set(conv) & set(fwsec["params"]))
        if both:
            _fail(path, "firmware.params.%s" % both[0], "given twice: also by [compensation]")
        fwsec = dict(fwsec, params=dict(fwsec["params"], **conv))
    plant_cart(cart_path, override, path)       # checked now: a bad override is a load error
    _check_speeds(path, fwsec["params"], cart_path, param_table)
    ini = dict(sec["initial"])
    ini["phi"] = math.radians(ini["phi_deg"])
    ini["alpha"] = math.radians(ini["alpha_deg"])
    ini["phidot"] = math.radians(ini["phidot_dps"])
    ini["alphadot"] = math.radians(ini["alphadot_dps"])
    return Scenario(path=path, name=top["name"], description=top["description"], cart_path=cart_path,
                    configuration=top["configuration"], duration=top["duration"], seed=top["seed"],
                    initial=ini, firmware=fwsec, track=tr, load=sec["load"],
                    noise=sec["noise"], plant=sec["plant"], criteria=sec["criteria"], wiring=sec["wiring"],
                    disturbances=sorted(arrays["disturbance"], key=lambda d: d["t"]),
                    faults=sorted(arrays["fault"], key=lambda f: f["t"]),
                    serial=sorted(arrays["serial"], key=lambda s: s["t"]), cart_override=override)


def scenario_dir(root):
    return os.path.join(root, "hil", "scenarios")


def find_scenario(name_or_path, root):
    """A path, or a name in hil/scenarios (with or without .toml)."""
    if os.path.sep in name_or_path or name_or_path.endswith(".toml"):
        return name_or_path
    return os.path.join(scenario_dir(root), name_or_path + ".toml")


def load_scenario(name_or_path, root, param_table=None, elf=None):
    """The scenario, its firmware parameters checked against param_table, or else the
    table of `elf` (default: the tree's firmware/build/gyrocart.elf), the firmware it runs."""
    from .fwparams import default_elf, load_table
    path = find_scenario(name_or_path, root)
    if param_table is None:
        param_table = load_table(elf or default_elf(root))
    return parse_scenario(read_toml(path, "scenario file"), path, param_table)


def check_params(scn, param_table, elf):
    """The scenario's firmware parameters (after [gains]/[[schedule]] conversion) against
    the table of the ELF that will run it: a scenario loaded for one firmware and run on
    another still gets its clear error before any byte is sent."""
    where = "%s (on %s)" % (scn.path, elf)
    _check_params(where, "firmware.params", scn.firmware["params"], param_table)
    _check_speeds(where, scn.firmware["params"], scn.cart_path, param_table)
    for i, s in enumerate(scn.serial):
        if s["send"] == "params":
            _check_params(where, "serial[%d].params" % i, s["params"], param_table)
        elif s["send"] == "get":
            for name in s["params"]:
                if name not in param_table:
                    _fail(where, "serial[%d].params.%s" % (i, name), "no such firmware parameter")


def list_scenarios(root):
    d = scenario_dir(root)
    return sorted(f[:-5] for f in os.listdir(d) if f.endswith(".toml")) if os.path.isdir(d) else []
