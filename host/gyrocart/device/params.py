"""Parameters as the firmware describes them, in the units a person reads.

The firmware sends, for each parameter, a raw type, a fixed-point scale Q, a
unit and min/max/default in raw units (docs/protocol.md, PARAM_DESC).  The
host shows and accepts the scaled value raw / 2^Q and converts back
(gyrocart.protocol.params, the one model), validating against the range
*before* anything is sent; here: the command line's NAME=VALUE words and the
text of a value.
"""

from fractions import Fraction

# The one parameter model (descriptions, exact scaling, the table): gyrocart.protocol.params.
# ParamInfo is its Param under the name the device API has always used.
from ..protocol.params import Param as ParamInfo, ParamTable, exact  # noqa: F401
from .errors import ParameterError


def parse_assignments(words):
    """['name=value', ...] from the command line -> {name: 'value'} (text kept
    so that to_raw can parse it exactly); a repeated name is an error."""
    out = {}
    for word in words:
        name, sep, value = word.partition("=")
        name = name.strip()
        if not sep or not name or not value.strip():
            raise ParameterError("expected NAME=VALUE, got %r" % word)
        if name in out:
            raise ParameterError("%s given twice" % name)
        out[name] = value.strip()
    return out


def exactly(text, info, raw):
    """True when the value asked (a number or its text, '1/2' too) is exactly
    what `raw` holds: no rounding to the step 2^-Q happened."""
    try:
        asked = exact(text)
    except (ValueError, ZeroDivisionError, TypeError, OverflowError):
        return False
    return asked == Fraction(raw, 1 << info.q)


def format_value(info, raw):
    """Text of a scaled value: integers plainly, fractions with the fewest
    digits that identify the raw value (repr of an exact binary fraction)."""
    v = info.scaled(raw)
    return str(v) if isinstance(v, int) else repr(v)
