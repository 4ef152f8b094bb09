"""The firmware's parameter table as the HIL reads it from the firmware ELF it runs.

The firmware describes its own parameters: param_table.h is compiled into compact
flash tables (firmware/logic/params.c) that the firmware assembles into PARAM_DESC
replies: `param_entries`, an array of struct param_entry (the 16-bit min, max and
default, type, class and Q packed in `meta`, the unit's index), `param_names` (the
names, NUL-terminated, back to back in id order) and `param_units` (each unit's text
once, likewise).  A scenario names parameters by their wire name and gives raw
values; this module decodes those very tables from the ELF's section contents, so a
scenario is checked against the firmware that will run it, before any byte goes to
it.  The device tool discovers the same table over the wire (gyrocart.protocol).
"""

import functools
import os

from ..errors import InputFileError
from ..protocol.params import Param, ParamType
from . import layouts
from .elfsections import section_bytes
from .symbols import symbols

TABLE_SYMBOL = "param_entries"    # an array of struct param_entry (logic/params.c), its
                                  # layout from the ELF's debug information (layouts.py)
NAMES_SYMBOL = "param_names"      # the names, NUL-terminated, in id order
UNITS_SYMBOL = "param_units"      # the unit texts, NUL-terminated, indexed by entry.unit


def _meta(m):
    """(type, class, Q) of param_entry.meta (PARAM_META in logic/params.c)."""
    return m & 3, m >> 2 & 1, m >> 4


def _wide(ptype, raw):
    """A 16-bit raw limit or default widened as the firmware does (params_from_wire):
    signed for an I16 parameter, unsigned otherwise."""
    return raw - 0x10000 if ptype == ParamType.I16 and raw >= 0x8000 else raw

def default_elf(root):
    """The ELF `make firmware` builds in the tree at root."""
    return os.path.join(root, "firmware", "build", "gyrocart.elf")


def load_table(elf):
    """{wire name: protocol.params.Param} in id order, decoded from the ELF's flash tables
    (the same descriptions the tool gets over the wire)."""
    st = _stat(elf)
    return dict(_load_cached(os.path.realpath(str(elf)), st.st_mtime_ns, st.st_size, str(elf)))


def _stat(elf):
    try:
        return os.stat(str(elf))
    except OSError as exc:
        raise InputFileError("%s: cannot read the firmware ELF: %s (build it with `make firmware`)"
                             % (elf, exc.strerror)) from None


@functools.lru_cache(maxsize=8)
def _load_cached(path, _mtime_ns, _size, shown):
    syms = symbols(path)
    sym = syms.get(TABLE_SYMBOL)
    if sym is None:
        raise InputFileError("%s: no %s in the ELF: not a gyrocart firmware with its parameter table"
                             % (shown, TABLE_SYMBOL))
    addr, size = sym
    try:
        entry = layouts.load(path).struct("param_entry")
    except layouts.LayoutError as exc:
        raise InputFileError(str(exc)) from None
    if not size or size % entry.size:
        raise InputFileError("%s: %s is %d bytes, not a whole number of %d-byte entries"
                             % (shown, TABLE_SYMBOL, size, entry.size))
    raw = section_bytes(path, addr, size)
    count = size // entry.size
    names = _strings(path, syms, NAMES_SYMBOL, shown)
    units = _strings(path, syms, UNITS_SYMBOL, shown)
    if len(names) < count:
        raise InputFileError("%s: %s holds %d names for %d parameters" % (shown, NAMES_SYMBOL, len(names), count))
    out = []
    for i in range(count):
        d = layouts.decode(entry, raw[i * entry.size:(i + 1) * entry.size])
        ptype, cls, q = _meta(d["meta"])
        if d["unit"] >= len(units):
            raise InputFileError("%s: parameter description %d (%r) names unit %d of %d"
                                 % (shown, i, names[i], d["unit"], len(units)))
        p = Param(id=i, name=names[i], type=ptype, q=q, min=_wide(ptype, d["min"]),
                  max=_wide(ptype, d["max"]), default=_wide(ptype, d["def"]),
                  unit=units[d["unit"]], cls=cls)
        if p.problem():
            raise InputFileError("%s: parameter description %d (%r) does not decode (%s): %s"
                                 % (shown, i, p.name, p.problem(), p))
        out.append((p.name, p))
    return tuple(out)


def _strings(path, syms, name, shown):
    """The NUL-terminated strings packed back to back in the flash array `name`."""
    sym = syms.get(name)
    if sym is None:
        raise InputFileError("%s: no %s in the ELF: not a gyrocart firmware with its parameter table"
                             % (shown, name))
    addr, size = sym
    return [_cstr(s) for s in section_bytes(path, addr, size).split(b"\0")[:-1]]


def _cstr(b):
    return b.split(b"\0", 1)[0].decode("ascii", "replace")


def raw_bytes(param, value):
    """The 2-byte little-endian wire form of a raw value (docs/protocol.md, "Parameters")."""
    return param.wire(value)
