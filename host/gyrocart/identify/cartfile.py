"""The identified cart file: the prior file's text with the fitted values put in.

The output keeps the prior's layout and comments line for line (it is the same format,
and parse_cart reads it).  A value an experiment fitted gets its number, its 1-sigma
and the experiment in the comment, instead of ASSUMED; a value the experiments touch
but cannot determine keeps its prior and says why; a prior that had to move so that a
body stays a rigid body (the triangle inequality of its principal moments: cart.py)
says so.  Every other line is the prior's.
"""

import re

from ..errors import InputFileError, OutputFileError
from ..model.cart import parse_cart
from ..tomlfile import tomllib

_SECTION = re.compile(r"^\s*\[([A-Za-z0-9_]+)\]")
_ASSIGN = re.compile(r"^(\s*)([A-Za-z0-9_]+)(\s*=\s*)([^#\n]*?)(\s*)(#.*)?$")


def _strip_assumed(comment):
    text = (comment or "").lstrip("#").strip()
    text = re.sub(r"\bASSUMED\b:?\s*", "", text).strip(" ,;:")
    return text


class Entries:
    """What changes in the file: (section, key) -> line text of its new comment and value."""

    def __init__(self):
        self.fitted = {}        # (sec, key) -> (value, sigma, experiment)
        self.kept = {}          # (sec, key) -> reason (prior kept)
        self.moved = {}         # (sec, key) -> (value, reason)

    def fit(self, sec, key, value, sigma, experiment, note=""):
        self.fitted[(sec, key)] = (float(value), float(sigma), experiment, note)

    def keep(self, sec, key, reason):
        self.kept[(sec, key)] = reason

    def move(self, sec, key, value, reason):
        self.moved[(sec, key)] = (float(value), reason)


def render(prior_text, entries, header):
    """The new file's text."""
    out = ["# " + line if line else "#" for line in header] + [""]
    sec = ""
    done = set()
    for line in prior_text.splitlines():
        m = _SECTION.match(line)
        if m:
            sec = m.group(1)
            out.append(line)
            continue
        m = _ASSIGN.match(line)
        key = (sec, m.group(2)) if m else None
        if key in entries.fitted:
            v, s, exp, extra = entries.fitted[key]
            rel = 100.0 * s / abs(v) if v else float("inf")
            orig = _strip_assumed(m.group(6))
            note = "+- %.2g (1 sigma, %.2g %%) from the %s experiment" % (s, rel, exp)
            out.append("%s%s%s%s   # %s%s%s" % (m.group(1), m.group(2), m.group(3), _num(v), note,
                                                " (" + extra + ")" if extra else "",
                                                "; " + orig if orig else ""))
            done.add(key)
        elif key in entries.moved:
            v, why = entries.moved[key]
            out.append("%s%s%s%s   # ASSUMED, moved from %s: %s" % (
                m.group(1), m.group(2), m.group(3), _num(v), m.group(4).strip(), why))
            done.add(key)
        elif key in entries.kept:
            orig = (m.group(6) or "").lstrip("#").strip()
            out.append("%s   # not determined by identify (%s), prior kept%s" % (
                line.split("#")[0].rstrip(), entries.kept[key], "; " + orig if orig else ""))
            done.add(key)
        else:
            out.append(line)
    missing = (set(entries.fitted) | set(entries.moved) | set(entries.kept)) - done
    if missing:
        raise InputFileError("the prior cart file has no line for %s" % ", ".join(
            "%s.%s" % k for k in sorted(missing)))
    return "\n".join(out) + "\n"


def _num(v):
    return "%.6g" % v


def write(path, text, source="identified cart"):
    """Check that the text is a cart file, then write it (nothing written if not)."""
    parse_cart(tomllib.loads(text), path)
    try:
        with open(path, "w") as f:
            f.write(text)
    except OSError as exc:
        raise OutputFileError("%s: cannot write the %s: %s" % (path, source, exc.strerror)) from None
