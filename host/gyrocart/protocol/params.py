"""The host's one model of the firmware's parameters (docs/protocol.md, "Parameters").

The firmware describes each parameter itself (firmware/logic/param_table.h, compiled into
compact flash tables, params.c): a raw type, a fixed-point scale Q, a unit, a class and
min/max/default in raw units.  The tool reads the descriptions over the wire (PARAM_DESC),
the HIL from the ELF it runs (gyrocart.hil.fwparams); both get a ParamTable of Param.

One scaling, exact: the value a person reads is raw / 2^Q; a value given (a number, or
its text, "1/8" too) becomes the nearest raw step, computed on the exact rational value
(fractions.Fraction; ties to even), then checked against [min, max].  For a float this is
the same as round(value * 2^Q), which is exact for binary floats.

Also here: the wire codes of the types and classes, the range of each type, and the
16-bit wire form of a raw value.
"""

import difflib
import enum
from dataclasses import dataclass
from fractions import Fraction


class ParamType(enum.IntEnum):
    """PARAM_DESC `type`: params.h PT_*."""
    U8 = 1
    U16 = 2
    I16 = 3


class ParamClass(enum.IntEnum):
    """PARAM_DESC `class`: when a parameter may change (firmware/logic/param_table.h)."""
    LIVE = 0                # also while BALANCING (gains, trims)
    IDLE = 1                # not while BALANCING: the set is refused with E_LOCKED


TYPE_RANGE = {ParamType.U8: (0, 255), ParamType.U16: (0, 65535), ParamType.I16: (-32768, 32767)}


def wire_to_raw(word, ptype):
    """A 16-bit wire value as the parameter's raw value (signed for i16)."""
    if ParamType(ptype) == ParamType.I16 and word >= 0x8000:
        return word - 0x10000
    return word


def raw_to_wire(raw):
    """A raw value (-32768..65535) as its 16-bit wire value."""
    if not -32768 <= raw <= 65535:
        raise ValueError("raw value %r does not fit 16 bits" % (raw,))
    return raw & 0xFFFF


def exact(value):
    """The exact rational value of a number or of its text ('0.1', '1/8', ' 2e-1 ');
    ValueError/TypeError/ZeroDivisionError/OverflowError as Fraction raises them."""
    return Fraction(value.strip()) if isinstance(value, str) else Fraction(value)


def nearest_raw(value, q):
    """The raw value nearest to value * 2^q (exact; ties to even), unchecked."""
    return round(exact(value) * (1 << q))


def _parameter_error(text):
    from ..device.errors import ParameterError      # the tool's exit status for it
    return ParameterError(text)


class _Described:
    """What every parameter description can do: its names, its scaling, its range, its wire
    form (Param, and the PARAM_DESC reply ParamDesc, which carries one)."""

    @property
    def class_name(self):
        """'live': may change while the cart balances; 'idle': only when it does not."""
        try:
            return ParamClass(self.cls).name.lower()
        except ValueError:
            return "class%d" % self.cls

    @property
    def type_name(self):
        try:
            return ParamType(self.type).name.lower()
        except ValueError:
            return "type%d" % self.type

    def scaled(self, raw):
        """The value a person reads: raw / 2^Q, an int when Q = 0.

        A float with Q > 0 is exact (a binary fraction), and repr() prints
        it with the fewest digits that read back to the same raw value.
        """
        return raw if self.q == 0 else raw / (1 << self.q)

    def to_raw(self, value):
        """Raw integer for a scaled value (a number or its text), checked
        against [min, max]; the value is rounded to the nearest step 2^-Q.
        ParameterError (also a ValueError) otherwise."""
        try:
            raw = nearest_raw(value, self.q)
        except (ValueError, ZeroDivisionError, TypeError):
            raise _parameter_error("%s: %r is not a number" % (self.name, value)) from None
        except OverflowError:                   # Fraction(inf)
            raise _parameter_error("%s: %r is not a finite number" % (self.name, value)) from None
        if not self.min <= raw <= self.max:
            raise _parameter_error(
                "%s = %s is out of range [%s, %s] %s" % (
                    self.name, value if isinstance(value, str) else repr(value),
                    self.scaled(self.min), self.scaled(self.max), self.unit))
        return raw

    def in_range(self, raw):
        return self.min <= raw <= self.max

    def wire(self, raw):
        """The 2-byte little-endian wire form of a raw value."""
        return raw_to_wire(int(raw)).to_bytes(2, "little")

    def describe(self):
        """A dict for --json output and backups (scaled values)."""
        return {"id": self.id, "name": self.name, "type": self.type_name, "q": self.q,
                "class": self.class_name, "unit": self.unit, "min": self.scaled(self.min), "max": self.scaled(self.max),
                "default": self.scaled(self.default)}

    def problem(self):
        """Why this description cannot be right (a type with a range the limits leave,
        no name, Q of 16 or more, an unknown class), or None."""
        try:
            lo, hi = TYPE_RANGE[ParamType(self.type)]
        except ValueError:
            return "unknown type %r" % (self.type,)
        if self.cls not in tuple(ParamClass):
            return "unknown class %r" % (self.cls,)
        if not (self.name and lo <= self.min <= self.default <= self.max <= hi and 0 <= self.q < 16):
            return "limits, name or scale do not fit its type"
        return None



@dataclass(frozen=True)
class Param(_Described):
    """One parameter's description; all limits are raw integers."""

    id: int
    name: str
    type: int
    q: int
    min: int
    max: int
    default: int
    unit: str
    cls: int = 0            # PARAM_DESC class: 0 LIVE (also while balancing), 1 IDLE (not then)

    @classmethod
    def from_desc(cls, d):
        """From a PARAM_DESC reply (messages.ParamDesc)."""
        return cls(id=d.id, name=d.name, type=int(d.type), q=d.q, min=d.min, max=d.max,
                   default=d.default, unit=d.unit, cls=int(d.cls))



@dataclass
class ParamDesc(_Described):
    """A PARAM_DESC reply: the status and the table's count, and the description."""
    status: int
    id: int
    count: int
    type: int
    q: int
    min: int
    max: int
    default: int
    name: str
    unit: str
    cls: int = ParamClass.LIVE

    def to_physical(self, raw):
        return raw / (1 << self.q)

    def from_physical(self, value):
        """The raw value nearest to a physical value; ValueError if out of range."""
        return self.to_raw(value)

    def check(self, raw):
        if not self.min <= raw <= self.max:
            raise ValueError("%s = %r (raw) is outside [%d, %d]" % (self.name, raw, self.min, self.max))
        return raw


class ParamTable:
    """All parameters of a firmware, in id order, by name and by id.

    table[name] and table[id] look one up (KeyError / IndexError); `name in table`;
    iteration gives the descriptions in id order."""

    def __init__(self, params):
        self.params = list(params)
        self.by_name = {p.name: p for p in self.params}
        self.by_id = {p.id: p for p in self.params}

    @property
    def infos(self):
        return self.params

    @classmethod
    def from_descs(cls, descs):
        """From PARAM_DESC replies for ids 0..count-1 (any order); ProtocolError when one
        is missing, repeated or failed."""
        from .messages import ProtocolError, Status, status_name
        descs = sorted(descs, key=lambda d: d.id)
        bad = [d for d in descs if d.status != Status.OK]
        if bad:
            raise ProtocolError("parameter %d described with %s" % (bad[0].id, status_name(bad[0].status)))
        count = descs[0].count if descs else 0
        if [d.id for d in descs] != list(range(count)) or any(d.count != count for d in descs):
            raise ProtocolError("descriptions do not cover ids 0..%d exactly once" % (count - 1))
        return cls(descs)

    def __iter__(self):
        return iter(self.params)

    def __len__(self):
        return len(self.params)

    def __contains__(self, name):
        return name in self.by_name

    def __getitem__(self, key):
        if isinstance(key, str):
            try:
                return self.by_name[key]
            except KeyError:
                raise KeyError("no parameter named %r" % key) from None
        return self.params[key]

    def names(self):
        return [p.name for p in self.params]

    def suggest(self, name):
        """Names the user may have meant: the same name in another case, or else
        the closest spellings (difflib)."""
        same = [n for n in self.by_name if n.lower() == name.lower()]
        if same:
            return same
        close = difflib.get_close_matches(name.lower(), [n.lower() for n in self.by_name], n=3,
                                          cutoff=0.7)
        lower = {n.lower(): n for n in self.by_name}
        return [lower[c] for c in close]

    def unknown(self, name):
        """The message for a name the firmware does not have, with suggestions."""
        close = self.suggest(name)
        hint = " (did you mean %s?)" % " or ".join(close) if close else ""
        return "unknown parameter %r%s" % (name, hint)

    def lookup(self, name):
        """The Param for a name; ParameterError (with a suggestion) if unknown."""
        try:
            return self.by_name[name]
        except KeyError:
            raise _parameter_error(self.unknown(name)) from None

    def raw_assignments(self, values):
        """{name: scaled value or text} -> [(Param, raw)], every name and
        value checked first; the first problem raises ParameterError listing
        all of them, so nothing is sent when anything is wrong."""
        from ..device.errors import ParameterError
        out, problems = [], []
        for name, value in values.items():
            try:
                info = self.lookup(name)
                out.append((info, info.to_raw(value)))
            except ParameterError as exc:
                problems.append(str(exc))
        if problems:
            raise _parameter_error("; ".join(problems) + " - nothing was sent")
        return out

    def set_entries(self, physical):
        """(id, raw) pairs for PARAM_SET from {name: physical value}; KeyError for an
        unknown name, ParameterError (a ValueError) for a value out of range."""
        return [(self[name].id, self[name].to_raw(value)) for name, value in physical.items()]

    def values(self, reply):
        """{name: raw value} from a PARAM_GET/PARAM_SET reply (messages.ParamValues)."""
        return {self.params[i].name: wire_to_raw(w, self.params[i].type)
                for i, w in reply.values if i < len(self.params)}
