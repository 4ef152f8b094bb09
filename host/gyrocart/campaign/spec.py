"""Campaign files (TOML): which scenario, over which uncertainty, how many runs.

    name = "friction"                 # required
    description = "..."
    scenario = "balance"              # a name in hil/scenarios, or a path (relative to this file)
    cart_file = "identified.toml"     # the nominal cart (default: the scenario's); a value in
                                      # it may carry its +-: { value = 0.08, sd = 0.004 }
    runs = 200                        # required
    seed = 1                          # each run's seed follows from it and the run's index

    [gains]                           # the gain set the firmware runs (default: the scenario's)
    K_alpha = -0.1434                 # SI gains as in a scenario's [gains] ...
    C_alpha = 0.05578
    K_phi = 3.1765
    # ... or a design on the nominal cart:  method = "lqr"  (phidot = true for four gains)

    [compensation]                    # the firmware's gimbal friction compensation (default:
    dither = 0.2                      # the scenario's), SI as a scenario's [compensation]:
    dither_ticks = 10                 # coulomb, width, viscous, dither, dither_ticks

    [cart]      "section.key" = DIST  # any number of the cart file (body.d1, wheel.m_G, ...)
    [sensors]   tilt_offset_deg, gimbal_offset_deg      (the encoders' zero errors)
    [friction]  gimbal_coulomb, gimbal_viscous, wheel_coulomb, wheel_viscous
                                      # tau_c and b_m at the motor shaft (N m, N m s/rad)
    [supply]    V_s                   # the bridges' supply (V)
    [push]      force_n, t, duration  # one more push ([[disturbance]] of the scenario)
    [initial]   phi_deg, alpha_deg, phidot_dps, alphadot_dps
    [criteria]  the scenario's [criteria] keys, fixed values: they replace the scenario's
                (rest_after_s, rest_phi_deg, rest_alpha_deg: at rest from then on, as there)

DIST is a number (that value in every run) or a table:
    { dist = "normal", mean = M, sd = S }      mean defaults to the nominal value;
                                               low, high (optional) truncate it
    { dist = "uniform", low = A, high = B }

A value of the cart file given as { value = V, sd = S } is the identified value and its
standard deviation: it is sampled as { dist = "normal", mean = V, sd = S } unless the
campaign's [cart] names the key itself.  Every bad entry is a one-line InputFileError
naming the file and the key.  The gains and the compensation are converted to the
firmware's raw values once, with the nominal cart (the firmware holds fixed values whatever
the real cart is); the gimbal's friction in [friction] is the plant's, which the
compensation does not follow.  A scenario's [cart_override] applies to every sample's
plant, so a campaign may not also vary a value it sets.
"""

import copy
import math
import os
from dataclasses import dataclass, field

from ..errors import InputFileError
from ..tomlfile import read_toml

# section -> key -> (cart section, cart key, scale from the campaign's unit to the cart file's)
ALIASES = {
    "sensors": {"tilt_offset_deg": ("tilt_encoder", "offset", math.pi / 180),
                "gimbal_offset_deg": ("gimbal_encoder", "offset", math.pi / 180)},
    "friction": {"gimbal_coulomb": ("gimbal_motor", "tau_c", 1.0),
                 "gimbal_viscous": ("gimbal_motor", "b_m", 1.0),
                 "wheel_coulomb": ("wheel_motor", "tau_c", 1.0),
                 "wheel_viscous": ("wheel_motor", "b_m", 1.0)},
    "supply": {"V_s": ("bridge", "V_s", 1.0)},
}
INITIAL = ("phi_deg", "alpha_deg", "phidot_dps", "alphadot_dps")
PUSH = {"force_n": None, "t": None, "duration": 0.05}      # None: required
TOP = {"name", "description", "scenario", "cart_file", "runs", "seed"}
SECTIONS = ("cart", "sensors", "friction", "supply", "push", "initial", "criteria", "gains", "compensation")
MAX_RUNS = 10_000_000
GAIN_KEYS = ("K_alpha", "C_alpha", "K_phi", "K_phidot")
DESIGN_METHODS = ("lqr",)


@dataclass(frozen=True)
class Dist:
    kind: str                  # "fixed", "normal", "uniform"
    a: float                   # fixed: the value; normal: mean; uniform: low
    b: float = 0.0             # normal: sd; uniform: high
    low: float = -math.inf     # normal: truncation
    high: float = math.inf

    def describe(self):
        if self.kind == "fixed":
            return "%g" % self.a
        if self.kind == "uniform":
            return "uniform %g .. %g" % (self.a, self.b)
        cut = "" if math.isinf(self.low) and math.isinf(self.high) else \
            " in %g .. %g" % (self.low, self.high)
        return "normal %g +- %g%s" % (self.a, self.b, cut)


@dataclass(frozen=True)
class Param:
    """One varied quantity: its column name, where it goes, its distribution."""
    name: str                  # "cart.body.d1", "friction.gimbal_coulomb", "initial.phi_deg", "push.t"
    target: tuple              # ("cart", section, key, scale) | ("initial", key) | ("push", key)
    dist: Dist


@dataclass
class Campaign:
    path: str
    name: str
    description: str
    runs: int
    seed: int
    scenario_path: str
    scenario_doc: dict         # the scenario file as read (TOML document)
    cart_doc: dict             # the nominal cart file, plain (no +- tables)
    cart_path: str
    fw_params: dict            # {wire name: raw}: the scenario's firmware params with the gains
    gains_si: dict             # the SI gains that fw_params holds, if given as such (else {})
    compensation: object = None    # model.compensation.Compensation that fw_params holds (SI)
    params: list = field(default_factory=list)     # [Param]: [cart], identified, aliases, [initial], [push]
    criteria: dict = field(default_factory=dict)   # replaces the scenario's keys
    push: dict = field(default_factory=dict)       # key -> fixed value (the varied are in params)
    text_hash: str = ""        # of the campaign, scenario and cart files: --resume checks it

    @property
    def varied(self):
        return [p for p in self.params if p.dist.kind != "fixed"]


def _fail(path, key, msg):
    raise InputFileError("%s: %s: %s" % (path, key, msg))


def _number(path, key, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        _fail(path, key, "must be a number, got %r" % (v,))
    v = float(v)
    if not math.isfinite(v):
        _fail(path, key, "must be finite, got %r" % v)
    return v


def parse_dist(path, key, v, nominal=None):
    """A Dist from a number or a distribution table."""
    if not isinstance(v, dict):
        return Dist("fixed", _number(path, key, v))
    kind = v.get("dist")
    if kind not in ("normal", "uniform"):
        _fail(path, key + ".dist", 'must be "normal" or "uniform", got %r' % (kind,))
    allowed = {"normal": ("dist", "mean", "sd", "low", "high"), "uniform": ("dist", "low", "high")}[kind]
    for k in v:
        if k not in allowed:
            _fail(path, "%s.%s" % (key, k), "unknown key for a %s distribution (%s)"
                  % (kind, ", ".join(allowed[1:])))
    if kind == "uniform":
        for k in ("low", "high"):
            if k not in v:
                _fail(path, "%s.%s" % (key, k), "missing key")
        lo, hi = _number(path, key + ".low", v["low"]), _number(path, key + ".high", v["high"])
        if not lo < hi:
            _fail(path, key + ".high", "must be above low (%g), got %g" % (lo, hi))
        return Dist("uniform", lo, hi)
    if "sd" not in v:
        _fail(path, key + ".sd", "missing key")
    sd = _number(path, key + ".sd", v["sd"])
    if not sd > 0:
        _fail(path, key + ".sd", "must be positive, got %g" % sd)
    if "mean" in v:
        mean = _number(path, key + ".mean", v["mean"])
    elif nominal is not None:
        mean = nominal
    else:
        _fail(path, key + ".mean", "missing key (there is no nominal value to default to)")
    lo = _number(path, key + ".low", v["low"]) if "low" in v else -math.inf
    hi = _number(path, key + ".high", v["high"]) if "high" in v else math.inf
    if not lo < hi:
        _fail(path, key + ".high", "must be above low (%g), got %g" % (lo, hi))
    if not lo <= mean <= hi:
        _fail(path, key + ".mean", "%g is outside low .. high (%g .. %g)" % (mean, lo, hi))
    return Dist("normal", mean, sd, lo, hi)


def split_identified(doc, path):
    """(plain cart document, {"section.key": (value, sd)}): the identified +- of a cart file."""
    plain, pm = copy.deepcopy(doc), {}
    for sec, t in doc.items():
        if not isinstance(t, dict):
            continue
        for k, v in t.items():
            if isinstance(v, dict):
                key = "%s.%s" % (sec, k)
                if set(v) != {"value", "sd"}:
                    _fail(path, key, "a value with its +- is { value = V, sd = S }, got keys %s"
                          % ", ".join(sorted(v)))
                val, sd = _number(path, key + ".value", v["value"]), _number(path, key + ".sd", v["sd"])
                if not sd > 0:
                    _fail(path, key + ".sd", "must be positive, got %g" % sd)
                plain[sec][k] = val
                pm[key] = (val, sd)
    return plain, pm


def _cart_key(path, key, cart_doc):
    """(section, key) of a [cart] entry, checked against the cart file's schema."""
    from ..model.cart import SCHEMA, LOAD_INERTIA, LOAD_POLAR, LOAD_XYZ
    parts = key.split(".")
    if len(parts) != 2:
        _fail(path, "cart." + key, 'a cart value is named "section.key" (e.g. "body.d1")')
    sec, k = parts
    numeric = dict(SCHEMA)
    numeric["load"] = dict(LOAD_INERTIA, **{x: "any" for x in LOAD_XYZ + LOAD_POLAR})
    numeric["track"] = {"speed": "any", "gamma": "any", "r": "any", "d_w": "nonneg"}
    if sec not in numeric or k not in numeric[sec]:
        _fail(path, "cart." + key, "no such number in a cart file")
    if numeric[sec][k] == "count":
        _fail(path, "cart." + key, "a whole count of the encoder: not varied (the firmware is built for it)")
    if k not in cart_doc.get(sec, {}):
        _fail(path, "cart." + key, "the nominal cart file has no %s" % key)
    return sec, k


def _gains(path, t, cart, table):
    """(raw firmware gains, SI gains) of the campaign's [gains]."""
    from ..hil import gains as G
    if not isinstance(t, dict):
        _fail(path, "gains", "must be a table [gains]")
    if "method" in t:
        for k in t:
            if k not in ("method", "phidot"):
                _fail(path, "gains." + k, "unknown key with method (method, phidot)")
        if t["method"] not in DESIGN_METHODS:
            _fail(path, "gains.method", "must be one of %s, got %r" % (", ".join(map(repr, DESIGN_METHODS)),
                                                                      t["method"]))
        phidot = t.get("phidot", False)
        if not isinstance(phidot, bool):
            _fail(path, "gains.phidot", "must be true or false, got %r" % (phidot,))
        from ..errors import GyrocartError
        from ..model import design
        try:
            si = dict(design.lqr(cart, use_phidot=phidot)["gains"])
        except GyrocartError as exc:
            _fail(path, "gains.method", "the design failed: %s" % exc)
    else:
        for k in t:
            if k not in GAIN_KEYS:
                _fail(path, "gains." + k, "unknown key (%s, or method)" % ", ".join(GAIN_KEYS))
        for k in GAIN_KEYS[:3]:
            if k not in t:
                _fail(path, "gains." + k, "missing key")
        si = {k: _number(path, "gains." + k, t[k]) for k in GAIN_KEYS if k in t}
    return G.to_raw(cart, si, table, path + ": gains"), si


def _compensation(path, t, cart, table):
    """(raw ff_coulomb .. dither_ticks, Compensation) of a [compensation] (a scenario's or
    the campaign's), converted with the nominal cart."""
    from ..hil import gains as G
    from ..hil import scenario as S
    from ..model.compensation import Compensation
    try:
        comp = Compensation(**S._fields(path, "compensation.", t, S.COMPENSATION))
    except ValueError as exc:
        _fail(path, "compensation", str(exc))
    return G.compensation_to_raw(cart, comp, table, path), comp


def _override_keys(scn_doc):
    t = scn_doc.get("cart_override", {})
    return {"%s.%s" % (sec, k) for sec, v in t.items() if isinstance(v, dict) for k in v}


def parse_campaign(doc, path, root, table):
    """A Campaign from a parsed TOML document; `table` is the firmware's parameter table."""
    from ..hil import scenario as S
    from ..model.cart import parse_cart
    for k in doc:
        if k not in TOP and k not in SECTIONS:
            _fail(path, k, "unknown key")
    for k in ("name", "scenario", "runs"):
        if k not in doc:
            _fail(path, k, "missing key")
    for k in ("name", "description", "scenario", "cart_file"):
        if k in doc and not isinstance(doc[k], str):
            _fail(path, k, "must be a string, got %r" % (doc[k],))
    runs, seed = doc["runs"], doc.get("seed", 0)
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_RUNS:
        _fail(path, "runs", "must be a whole number 1 .. %d, got %r" % (MAX_RUNS, runs))
    if isinstance(seed, bool) or not isinstance(seed, int) or S.seed_problem(seed):
        _fail(path, "seed", "must be a whole number 0 .. 2^63-1, got %r" % (seed,))
    for k in SECTIONS:
        if k in doc and not isinstance(doc[k], dict):
            _fail(path, k, "must be a table [%s]" % k)
    here = os.path.dirname(os.path.abspath(path))

    # the scenario, as a file and parsed (its own checks, its own messages)
    name = doc["scenario"]
    spath = S.find_scenario(name, root)
    if (os.path.sep in name or name.endswith(".toml")) and not os.path.isabs(name):
        spath = os.path.join(here, name)
    if not os.path.isfile(spath):
        _fail(path, "scenario", "no such scenario: %s" % name)
    scn_doc = read_toml(spath, "scenario file")
    scn = S.parse_scenario(scn_doc, spath, table)

    # the nominal cart: the campaign's, else the scenario's
    if "cart_file" in doc:
        cf = doc["cart_file"]
        cpath = cf if os.path.isabs(cf) else os.path.join(here, cf)
        if not os.path.isfile(cpath):
            _fail(path, "cart_file", "no such cart file: %s" % cf)
    else:
        cpath = scn.cart_path
    cart_doc, identified = split_identified(read_toml(cpath, "cart file"), cpath)
    cart = parse_cart(cart_doc, cpath)

    # the gains: the campaign's (converted with the nominal cart), else the scenario's
    fw = dict(scn.firmware["params"])
    gains_si = dict(scn_doc.get("gains", {})) if isinstance(scn_doc.get("gains"), dict) else {}
    if "gains" in doc:
        if "schedule" in scn_doc:
            _fail(path, "gains", "the scenario has a [[schedule]]: give the gains there, not both")
        raw, gains_si = _gains(path, doc["gains"], cart, table)
        fw.update(raw)
    elif "cart_file" in doc and ("gains" in scn_doc or "schedule" in scn_doc):
        # the scenario's SI gains, converted with this campaign's nominal cart
        from ..hil import gains as G
        if "gains" in scn_doc:
            fw.update(G.to_raw(cart, {k: float(v) for k, v in gains_si.items()}, table, spath))
        else:
            fw.update(G.schedule_to_raw(cart, scn_doc["schedule"], table, spath))

    # the compensation: the campaign's, else the scenario's (converted with this nominal cart),
    # else the firmware's defaults (what fw holds then)
    from ..hil import gains as G
    comp = None
    if "compensation" in doc:
        raw, comp = _compensation(path, doc["compensation"], cart, table)
        fw.update(raw)
    elif isinstance(scn_doc.get("compensation"), dict):
        raw, comp = _compensation(spath, scn_doc["compensation"], cart, table)
        fw.update(raw)
    else:
        comp = G.compensation_from_raw(cart, {n: fw.get(n, table[n].default) for n in G.COMP_NAMES.values()},
                                       table)
    overridden = _override_keys(scn_doc)

    params = []
    cart_t = doc.get("cart", {})
    named = set()
    for key, v in cart_t.items():
        sec, k = _cart_key(path, key, cart_doc)
        if "%s.%s" % (sec, k) in overridden:
            _fail(path, "cart." + key, "the scenario's [cart_override] sets it for every run: vary it or "
                  "override it, not both")
        nominal = cart_doc[sec][k]
        named.add("%s.%s" % (sec, k))
        params.append(Param("cart.%s.%s" % (sec, k), ("cart", sec, k, 1.0),
                            parse_dist(path, "cart." + key, v, nominal)))
    for key, (val, sd) in identified.items():
        if key not in named:
            sec, k = _cart_key(cpath, key, cart_doc)     # a count carries no +-: its own line
            params.append(Param("cart." + key, ("cart", sec, k, 1.0), Dist("normal", val, sd)))
    for sec, spec in ALIASES.items():
        t = doc.get(sec, {})
        for key, v in t.items():
            if key not in spec:
                _fail(path, "%s.%s" % (sec, key), "unknown key (%s)" % ", ".join(spec))
            csec, ck, scale = spec[key]
            if "%s.%s" % (csec, ck) in overridden:
                _fail(path, "%s.%s" % (sec, key), "the scenario's [cart_override] sets %s.%s for every run: "
                      "vary it or override it, not both" % (csec, ck))
            nominal = cart_doc[csec][ck] / scale
            params.append(Param("%s.%s" % (sec, key), ("cart", csec, ck, scale),
                                parse_dist(path, "%s.%s" % (sec, key), v, nominal)))
    for key, v in doc.get("initial", {}).items():
        if key not in INITIAL:
            _fail(path, "initial." + key, "unknown key (%s)" % ", ".join(INITIAL))
        nominal = scn_doc.get("initial", {}).get(key, 0.0)
        params.append(Param("initial." + key, ("initial", key),
                            parse_dist(path, "initial." + key, v, nominal)))
    push = {}
    t = doc.get("push", {})
    for key, v in t.items():
        if key not in PUSH:
            _fail(path, "push." + key, "unknown key (%s)" % ", ".join(PUSH))
        d = parse_dist(path, "push." + key, v)
        if d.kind == "fixed":
            push[key] = d.a
        else:
            params.append(Param("push." + key, ("push", key), d))
    if t:
        for key, default in PUSH.items():
            if key not in t:
                if default is None:
                    _fail(path, "push." + key, "missing key")
                push[key] = default

    criteria = {}
    spec = S.SECTIONS["criteria"]
    for key, v in doc.get("criteria", {}).items():
        if key not in spec:
            _fail(path, "criteria." + key, "unknown key (the scenario's [criteria] keys)")
        criteria[key] = S._value(path, "criteria." + key, v, spec[key][0])
    if "final_state" in criteria:
        S._choice(path, "criteria.final_state", criteria["final_state"], S.FINAL_STATES)

    camp = Campaign(path=path, name=doc["name"], description=doc.get("description", ""), runs=runs,
                    seed=seed, scenario_path=spath, scenario_doc=scn_doc, cart_doc=cart_doc,
                    cart_path=cpath, fw_params=fw, gains_si=gains_si, compensation=comp, params=params,
                    criteria=criteria, push=push)
    camp.text_hash = _hash(path, spath, cpath)
    # every value of the distributions' nominal and extreme points must make a cart and
    # a scenario: checked on the nominal sample here (one clear line before any run)
    from .samples import sample_docs, check_docs
    from .sampling import nominal
    check_docs(camp, *sample_docs(camp, nominal(params), 0), table, what="%s: the nominal sample" % path)
    return camp


def _hash(*paths):
    import hashlib
    h = hashlib.sha256()
    for p in paths:
        with open(p, "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:16]


def load_campaign(path, root, table):
    return parse_campaign(read_toml(path, "campaign file"), path, root, table)
