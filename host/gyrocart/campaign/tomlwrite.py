"""Writing the TOML documents a campaign generates (a sample's scenario and cart files).

Only what those documents hold: numbers, strings, booleans, tables of them (a section,
or an inline table inside one) and arrays of such tables.  Floats are written with
repr(), which reads back as the same double: a replayed sample is the sample.
"""

import json
import math
import re

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k):
    return k if _BARE.match(k) else json.dumps(k)


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        return "{ " + ", ".join("%s = %s" % (_key(k), _value(x)) for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError("no TOML form for %r" % (v,))


def dumps(doc, header=""):
    """The TOML text of `doc` (a dict of scalars, tables and arrays of tables)."""
    out = [("# " + line).rstrip() for line in header.splitlines()]
    tables, arrays = [], []
    for k, v in doc.items():
        if isinstance(v, dict):
            tables.append((k, v))
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            arrays.append((k, v))
        else:
            out.append("%s = %s" % (_key(k), _value(v)))
    for k, t in tables:
        out.append("")
        out.append("[%s]" % _key(k))
        out.extend("%s = %s" % (_key(a), _value(b)) for a, b in t.items())
    for k, items in arrays:
        for t in items:
            out.append("")
            out.append("[[%s]]" % _key(k))
            out.extend("%s = %s" % (_key(a), _value(b)) for a, b in t.items())
    return "\n".join(out) + "\n"
