"""The firmware's description of its messages, and codecs built from it.

firmware/logic/msg_table.h defines every message once; the firmware build puts that
table, as text, into the ELF note section .note.gyrocart.msgs (firmware/logic/msg_desc.c).
The package carries a copy of that text (data/messages.desc, written by `make docs`
and checked against the built ELF by a test), so a host talking to a device needs no
ELF.  Text format: the protocol version, each layout followed by its fields in wire
order, then the messages:

    V <PROTO_VERSION>
    L <layout>
    F <field> <TYPE> <N> <meaning>           N values, or a string of <= N bytes (STR);
                                             N = * for a field of the repeated entry
    R <NAME> <TYPE> <request layout> <NMIN> <NMAX> <reply layout>
    U <NAME> <TYPE> <layout>                 unsolicited
"""

import functools
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Tuple

from ..errors import InputFileError

NOTE_SECTION = ".note.gyrocart.msgs"
NOTE_NAME = b"gyrocart\0"
PACKAGED = Path(__file__).resolve().parent.parent / "data" / "messages.desc"

# field type -> struct code; STR is a NUL-terminated string after the fixed part
_CODES = {"U8": "B", "U16": "H", "U32": "I", "I16": "h"}


class PayloadError(ValueError):
    """A payload that does not have its layout (messages turns it into a ProtocolError)."""


@dataclass(frozen=True)
class Field:
    name: str
    type: str           # U8, U16, U32, I16, STR
    count: int          # values (an array if > 1), or a string's maximum bytes with its NUL
    offset: int         # in the fixed part, or in the entry; None for a string
    doc: str = ""       # its meaning (docs/protocol.md)

    @property
    def size(self):
        return 0 if self.type == "STR" else struct.calcsize("<" + _CODES[self.type]) * self.count


@dataclass(frozen=True)
class Layout:
    name: str
    fields: Tuple[Field, ...]       # the fixed part, in wire order
    strings: Tuple[Field, ...]      # after it
    entry: Tuple[Field, ...]        # the repeated entry after the fixed part (or none)

    @functools.cached_property
    def _struct(self):
        return struct.Struct("<" + "".join("%d%s" % (f.count, _CODES[f.type]) for f in self.fields))

    @functools.cached_property
    def _entry_struct(self):
        return struct.Struct("<" + "".join(_CODES[f.type] for f in self.entry))

    @property
    def size(self):
        """Bytes of the fixed part."""
        return self._struct.size

    @property
    def entry_size(self):
        return self._entry_struct.size if self.entry else 0

    def unpack(self, payload, what):
        """{field: value} (arrays as tuples, strings as str, the entries as a list of
        tuples under "entries"); PayloadError if the payload does not fit the layout."""
        p = bytes(payload)
        n = self.size
        if self.strings:
            if len(p) < n:
                raise PayloadError("%s of %d bytes is too short" % (what, len(p)))
        elif self.entry:
            if len(p) < n or (len(p) - n) % self.entry_size:
                raise PayloadError("%s of %d bytes is not %d + %dn" % (what, len(p), n, self.entry_size))
        elif len(p) != n:
            raise PayloadError("%s: payload of %d bytes, expected %d" % (what, len(p), n))
        flat = iter(self._struct.unpack_from(p))
        out = {}
        for f in self.fields:
            vals = tuple(next(flat) for _ in range(f.count))
            out[f.name] = vals[0] if f.count == 1 else vals
        if self.strings:
            out.update(zip((f.name for f in self.strings), _strings(p[n:], len(self.strings), what)))
        if self.entry:
            es = self._entry_struct
            out["entries"] = [es.unpack_from(p, k) for k in range(n, len(p), es.size)]
        return out

    def pack(self, values):
        """The payload for {field: value} (as unpack gives); ValueError if a value does
        not fit its field."""
        flat = []
        for f in self.fields:
            v = values[f.name]
            flat.extend(v if f.count > 1 else (v,))
            if f.count > 1 and len(v) != f.count:
                raise ValueError("%s takes %d values, got %d" % (f.name, f.count, len(v)))
        try:
            out = self._struct.pack(*flat)
            for e in values.get("entries", ()) if self.entry else ():
                out += self._entry_struct.pack(*e)
        except struct.error as exc:
            raise ValueError("%s: %s" % (self.name, exc)) from None
        for f in self.strings:
            out += values[f.name].encode("ascii") + b"\0"
        return out


@dataclass(frozen=True)
class Message:
    name: str
    type: int
    request: Optional[Layout]       # None for an unsolicited frame
    nmin: int
    nmax: int
    reply: Layout                   # the reply's layout, or the unsolicited frame's

    def length_ok(self, n):
        """Whether a request payload of n bytes follows the length rule."""
        r = self.request
        if not r.entry:
            return n == r.size
        k, rest = divmod(n - r.size, r.entry_size)
        return n >= r.size and not rest and self.nmin <= k <= self.nmax


@dataclass(frozen=True)
class Description:
    text: str
    version: int                    # PROTO_VERSION
    layouts: Dict[str, Layout]
    messages: Dict[str, Message]    # by name, in the table's order (requests first)

    @functools.cached_property
    def by_type(self):
        return {m.type: m for m in self.messages.values()}

    def __getitem__(self, name):
        return self.messages[name]


def _strings(data, n, what):
    """Exactly n NUL-terminated ASCII strings filling data."""
    parts = bytes(data).split(b"\0")
    if len(parts) != n + 1 or parts[n] != b"":
        raise PayloadError("%s: expected %d NUL-terminated strings in %r" % (what, n, bytes(data)))
    try:
        return [p.decode("ascii") for p in parts[:n]]
    except UnicodeDecodeError:
        raise PayloadError("%s: strings are not ASCII: %r" % (what, bytes(data))) from None


def _layout(name, specs):
    """A Layout from its F lines' (field, TYPE, N, meaning)."""
    fields, strings, entry = [], [], []
    offset = entry_offset = 0
    for fname, ftype, n, doc in specs:
        if ftype not in _CODES and ftype != "STR":
            raise ValueError("layout %s: field %s has unknown type %s" % (name, fname, ftype))
        if n == "*":
            f = Field(fname, ftype, 1, entry_offset, doc)
            entry.append(f)
            entry_offset += f.size
        elif ftype == "STR":
            strings.append(Field(fname, ftype, int(n), None, doc))
        else:
            if strings:
                raise ValueError("layout %s: field %s after a string" % (name, fname))
            f = Field(fname, ftype, int(n), offset, doc)
            fields.append(f)
            offset += f.size
    if strings and entry:
        raise ValueError("layout %s has both strings and entries" % name)
    return Layout(name, tuple(fields), tuple(strings), tuple(entry))


def parse(text):
    """The Description in the text of the firmware's note (ValueError if malformed)."""
    specs, messages = {}, {}
    layouts = {}
    current = version = None
    for line in text.splitlines():
        t = line.split(None, 4) if line.startswith("F ") else line.split()
        if not t:
            continue
        try:
            if t[0] == "V":
                version = int(t[1])
            elif t[0] == "L":
                current = t[1]
                specs[current] = []
            elif t[0] == "F":
                specs[current].append((t[1], t[2], t[3], t[4] if len(t) > 4 else ""))
            elif t[0] in "RU":
                if not layouts:
                    layouts = {n: _layout(n, sp) for n, sp in specs.items()}
                if t[0] == "R":
                    name, code, req, nmin, nmax, rep = t[1:]
                    messages[name] = Message(name, int(code, 16), layouts[req], int(nmin), int(nmax), layouts[rep])
                else:
                    name, code, lay = t[1:]
                    messages[name] = Message(name, int(code, 16), None, 0, 0, layouts[lay])
            else:
                raise ValueError("unknown line kind %r" % t[0])
        except (KeyError, IndexError, ValueError) as exc:
            raise ValueError("message description, line %r: %s" % (line, exc)) from None
    if version is None:
        raise ValueError("message description without a version (V line)")
    return Description(text, version, layouts, messages)


def text_from_elf(elf):
    """The description's text from a firmware ELF (pyelftools); InputFileError if the
    file is not an ELF or has no such note."""
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile
    try:
        with open(str(elf), "rb") as f:
            sec = ELFFile(f).get_section_by_name(NOTE_SECTION)
            data = sec.data() if sec is not None else None
    except OSError as exc:
        raise InputFileError("%s: cannot read the firmware ELF: %s (build it with `make firmware`)"
                             % (elf, exc.strerror)) from None
    except ELFError as exc:
        raise InputFileError("%s: not an ELF file: %s" % (elf, exc)) from None
    if data is None:
        raise InputFileError("%s: no %s in the ELF (a firmware older than its message table?)"
                             % (elf, NOTE_SECTION))
    namesz, descsz, _ = struct.unpack_from("<III", data)
    start = 12 + (namesz + 3) // 4 * 4
    if data[12:12 + namesz] != NOTE_NAME or start + descsz > len(data):
        raise InputFileError("%s: %s is not the gyrocart note" % (elf, NOTE_SECTION))
    return data[start:start + descsz].decode("ascii")


@functools.lru_cache(maxsize=None)
def packaged():
    """The Description the package carries (data/messages.desc)."""
    return parse(PACKAGED.read_text(encoding="ascii"))
