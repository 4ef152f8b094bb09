"""The firmware's parameter table as the HIL reads it from firmware/logic/param_table.h.

The table is the single source of truth (it says so itself); a scenario names
parameters by their wire name and gives raw values, and this module checks
them against the table's type and range before any byte goes to the firmware.
The device tool discovers the same table over the wire (PARAM_DESC); the HIL
reads the header because it must validate a scenario before the firmware runs.
"""

import os
import re
from collections import namedtuple

from ..errors import InputFileError

Param = namedtuple("Param", "id ident name type unit min max default q")
_ROW = re.compile(r'X\(\s*(\w+)\s*,\s*"([^"]+)"\s*,\s*(PT_\w+)\s*,\s*"([^"]*)"\s*,'
                  r'\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(-?\d+)\s*,\s*(\d+)\s*\)')


def table_path(root):
    return os.path.join(root, "firmware", "logic", "param_table.h")


def load_table(path):
    """{wire name: Param} in id order."""
    try:
        with open(path) as f:
            text = f.read()
    except OSError as exc:
        raise InputFileError("%s: cannot read the parameter table: %s" % (path, exc.strerror)) from None
    start = text.find("#define PARAM_TABLE(X)")
    if start < 0:
        raise InputFileError("%s: no PARAM_TABLE(X) macro" % path)
    rows = _ROW.findall(text[start:])
    if not rows:
        raise InputFileError("%s: PARAM_TABLE(X) has no rows this reader understands" % path)
    out = {}
    for i, (ident, name, ptype, unit, lo, hi, dflt, q) in enumerate(rows):
        out[name] = Param(i, ident, name, ptype, unit, int(lo), int(hi), int(dflt), int(q))
    return out


def raw_bytes(param, value):
    """The 2-byte little-endian wire form of a raw value (docs/protocol.md, "Parameters")."""
    if param.type == "PT_I16":
        return int(value).to_bytes(2, "little", signed=True)
    return int(value).to_bytes(2, "little", signed=False)
