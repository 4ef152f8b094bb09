"""The firmware's parameter table as the HIL reads it from the firmware ELF it runs.

The firmware describes its own parameters: param_table.h is compiled into
`param_descs`, a flash array of struct param_desc (firmware/logic/params.h) that the
firmware sends over the wire as PARAM_DESC replies.  A scenario names parameters by
their wire name and gives raw values; this module decodes that very array from the
ELF's section contents, so a scenario is checked against the firmware that will run
it, before any byte goes to it.  The device tool discovers the same table over the
wire (gyrocart.protocol).
"""

import functools
import os

from ..errors import InputFileError
from ..protocol.params import Param
from . import layouts
from .elfsections import section_bytes
from .symbols import symbols

TABLE_SYMBOL = "param_descs"      # an array of struct param_desc (logic/params.h), its
                                  # layout from the ELF's debug information (layouts.py)


def default_elf(root):
    """The ELF `make firmware` builds in the tree at root."""
    return os.path.join(root, "firmware", "build", "gyrocart.elf")


def load_table(elf):
    """{wire name: protocol.params.Param} in id order, decoded from the ELF's `param_descs`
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
    sym = symbols(path).get(TABLE_SYMBOL)
    if sym is None:
        raise InputFileError("%s: no %s in the ELF: not a gyrocart firmware with its parameter table"
                             % (shown, TABLE_SYMBOL))
    addr, size = sym
    try:
        desc = layouts.load(path).struct("param_desc")
    except layouts.LayoutError as exc:
        raise InputFileError(str(exc)) from None
    if not size or size % desc.size:
        raise InputFileError("%s: %s is %d bytes, not a whole number of %d-byte descriptions"
                             % (shown, TABLE_SYMBOL, size, desc.size))
    raw = section_bytes(path, addr, size)
    out = []
    for i in range(size // desc.size):
        d = layouts.decode(desc, raw[i * desc.size:(i + 1) * desc.size])
        p = Param(id=i, name=_cstr(d["name"]), type=d["type"], q=d["q"], min=d["min"], max=d["max"],
                  default=d["def"], unit=_cstr(d["unit"]), cls=d["cls"])
        if p.problem():
            raise InputFileError("%s: parameter description %d (%r) does not decode (%s): %s"
                                 % (shown, i, p.name, p.problem(), p))
        out.append((p.name, p))
    return tuple(out)


def _cstr(b):
    return b.split(b"\0", 1)[0].decode("ascii", "replace")


def raw_bytes(param, value):
    """The 2-byte little-endian wire form of a raw value (docs/protocol.md, "Parameters")."""
    return param.wire(value)
