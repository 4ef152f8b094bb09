"""Memory layouts of the firmware's variables, read from the ELF's own debug information.

The HIL watches firmware variables (the tick counter, the tick's timing, the encoder
counts, the last decision of the control tick) and pokes I/O registers (TCCR0 to stop
the tick).  Where each member of a struct sits, how big it is and whether it is signed
is what the compiler decided: avr-gcc writes it into the ELF as DWARF (the firmware is
built with -g), and avr-libc's device start-up file describes the chip's I/O registers
the same way.  This module reads them with pyelftools, so no host code restates a
layout or an address:

    lay = layouts.load(elf)
    lay.variable("tick_in")          -> Type (kind "struct", members with offsets)
    lay.member("cart.last")          -> (offset, Type) of a member inside a variable
    lay.address("TCCR0")             -> data-space address of a variable or I/O register
    decode(type, raw)                -> the value: an int, or {member: value} (flattened)

decode() flattens a struct the way the HIL tests read it: scalars (integers, enums,
booleans, pointers) by member name, byte arrays as bytes, other arrays as name0,
name1, ..., and a nested struct's members under their own names.  A name that would
appear twice is an error (a layout this reader cannot show flat).

A missing or unreadable ELF, or one without debug information, is an InputFileError
(the one-line user error); a name the ELF does not describe is a LayoutError.
"""

import collections
import functools
import os

from ..errors import InputFileError

AVR_DATA_BASE = 0x800000          # avr-gcc places the data space here in the ELF
DW_OP_ADDR = 0x03
# DW_ATE_*: base type encodings
_SIGNED = {0x05, 0x06, 0x0d}      # signed, signed_char, signed_fixed
_BOOLEAN = 0x02
_FLOAT = 0x04

Member = collections.namedtuple("Member", "name offset type")


class LayoutError(KeyError):
    """A variable, struct or member the firmware ELF does not describe."""

    def __str__(self):
        return self.args[0] if self.args else "layout error"


class Type:
    """A C type as laid out in memory.

    kind     "int" (integers, enums, booleans, pointers), "float", "struct", "union", "array"
    size     bytes
    signed   for "int": two's complement
    members  for "struct"/"union": (Member(name, offset, Type), ...)
    element, count   for "array"
    name     the C name ("uint16_t", "struct quad"), for messages
    """

    __slots__ = ("kind", "size", "signed", "members", "element", "count", "name")

    def __init__(self, kind, size, name="", signed=False, members=(), element=None, count=0):
        self.kind, self.size, self.name, self.signed = kind, size, name, signed
        self.members, self.element, self.count = tuple(members), element, count

    def member(self, name):
        for m in self.members:
            if m.name == name:
                return m
        raise LayoutError("%s has no member %r (members: %s)"
                          % (self.name or self.kind, name, ", ".join(m.name for m in self.members)))

    def __repr__(self):
        return "Type(%s, %d bytes)" % (self.name or self.kind, self.size)


class Layouts:
    """The variables, struct types and addresses one ELF describes."""

    def __init__(self, variables, structs, addresses, shown):
        self._variables = variables      # name -> Type or None (ambiguous: two different types)
        self._structs = structs          # struct tag -> Type
        self._addresses = addresses      # name -> data-space address (or None: ambiguous)
        self.shown = shown

    def variable(self, name):
        """The Type of a global or file-static variable."""
        if name not in self._variables:
            raise LayoutError("%s: the ELF's debug information describes no variable %r"
                              % (self.shown, name))
        t = self._variables[name]
        if t is None:
            raise LayoutError("%s: %r names variables of different types in different files"
                              % (self.shown, name))
        return t

    def struct(self, tag):
        """The Type of `struct tag`."""
        try:
            return self._structs[tag]
        except KeyError:
            raise LayoutError("%s: the ELF's debug information describes no struct %s"
                              % (self.shown, tag)) from None

    def member(self, path):
        """(offset, Type) of "var.member.member..." from the start of var."""
        parts = path.split(".")
        t, off = self.variable(parts[0]), 0
        for p in parts[1:]:
            m = t.member(p)
            off += m.offset
            t = m.type
        return off, t

    def address(self, name):
        """The data-space address (0x20.. I/O, 0x100.. SRAM) of a variable or I/O register."""
        a = self._addresses.get(name)
        if a is None:
            raise LayoutError("%s: the ELF's debug information gives no single data address for %r"
                              % (self.shown, name))
        return a

    def __contains__(self, name):
        return self._variables.get(name) is not None


def load(elf):
    """The Layouts of a firmware ELF (read once per version of the file)."""
    elf = str(elf)
    try:
        st = os.stat(elf)
    except OSError as exc:
        raise InputFileError("%s: cannot read the firmware ELF: %s (build it with `make firmware`)"
                             % (elf, exc.strerror)) from None
    return _load_cached(os.path.realpath(elf), st.st_mtime_ns, st.st_size, elf)


@functools.lru_cache(maxsize=8)
def _load_cached(path, _mtime_ns, _size, shown):
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile
    try:
        with open(path, "rb") as f:
            ef = ELFFile(f)
            if not ef.has_dwarf_info():
                raise InputFileError("%s: the ELF has no debug information (build it with -g, as "
                                     "`make firmware` does)" % shown)
            return _read(ef.get_dwarf_info(), shown)
    except OSError as exc:
        raise InputFileError("%s: cannot read the firmware ELF: %s" % (shown, exc.strerror)) from None
    except ELFError as exc:
        raise InputFileError("%s: not a readable ELF file: %s" % (shown, exc)) from None


def _read(dwarf, shown):
    variables, structs, addresses = {}, {}, {}

    def put(table, name, value, same):
        if name in table and table[name] is not None and not same(table[name], value):
            table[name] = None
        elif name not in table:
            table[name] = value

    for cu in dwarf.iter_CUs():
        types = {}
        for die in cu.get_top_DIE().iter_children():
            name = _name(die)
            if die.tag == "DW_TAG_structure_type" and name and "DW_AT_declaration" not in die.attributes:
                put(structs, name, _type(die, types), _same)
            elif die.tag == "DW_TAG_variable" and name:
                decl = die
                if "DW_AT_specification" in die.attributes:
                    decl = die.get_DIE_from_attribute("DW_AT_specification")
                if "DW_AT_type" in decl.attributes:
                    put(variables, name, _type(decl.get_DIE_from_attribute("DW_AT_type"), types), _same)
                loc = die.attributes.get("DW_AT_location")
                if loc is not None and isinstance(loc.value, list) and len(loc.value) == 5 \
                        and loc.value[0] == DW_OP_ADDR:
                    a = int.from_bytes(bytes(loc.value[1:]), "little")
                    if a >= AVR_DATA_BASE:
                        put(addresses, name, a - AVR_DATA_BASE, lambda x, y: x == y)
    if not variables:
        raise InputFileError("%s: the ELF's debug information describes no variables" % shown)
    return Layouts(variables, structs, addresses, shown)


def _name(die):
    a = die.attributes.get("DW_AT_name")
    return a.value.decode("ascii", "replace") if a is not None else None


def _type(die, memo):
    """Type of a DWARF type DIE (typedefs and qualifiers seen through)."""
    key = die.offset
    if key in memo:
        return memo[key]
    tag = die.tag
    if tag in ("DW_TAG_typedef", "DW_TAG_volatile_type", "DW_TAG_const_type", "DW_TAG_restrict_type"):
        t = _type(die.get_DIE_from_attribute("DW_AT_type"), memo)
    elif tag == "DW_TAG_base_type":
        enc = die.attributes["DW_AT_encoding"].value
        kind = "float" if enc == _FLOAT else "int"
        t = Type(kind, die.attributes["DW_AT_byte_size"].value, _name(die), signed=enc in _SIGNED)
    elif tag == "DW_TAG_enumeration_type":
        size = die.attributes["DW_AT_byte_size"].value
        signed = any(c.attributes["DW_AT_const_value"].value < 0 for c in die.iter_children()
                     if c.tag == "DW_TAG_enumerator")
        t = Type("int", size, "enum %s" % (_name(die) or ""), signed=signed)
    elif tag == "DW_TAG_pointer_type":
        t = Type("int", die.attributes["DW_AT_byte_size"].value, "pointer")
    elif tag in ("DW_TAG_structure_type", "DW_TAG_union_type"):
        kind = "struct" if tag == "DW_TAG_structure_type" else "union"
        t = Type(kind, die.attributes["DW_AT_byte_size"].value, "%s %s" % (kind, _name(die) or ""))
        memo[key] = t                   # before the members: a struct may point to itself
        members = []
        for c in die.iter_children():
            if c.tag != "DW_TAG_member":
                continue
            if "DW_AT_bit_size" in c.attributes:
                raise LayoutError("%s.%s is a bit-field: not decoded here" % (t.name, _name(c)))
            members.append(Member(_name(c), _offset(c), _type(c.get_DIE_from_attribute("DW_AT_type"), memo)))
        t.members = tuple(members)
    elif tag == "DW_TAG_array_type":
        elem = _type(die.get_DIE_from_attribute("DW_AT_type"), memo)
        count = 1
        for c in die.iter_children():
            if c.tag == "DW_TAG_subrange_type":
                if "DW_AT_count" in c.attributes:
                    count *= c.attributes["DW_AT_count"].value
                elif "DW_AT_upper_bound" in c.attributes:
                    count *= c.attributes["DW_AT_upper_bound"].value + 1
                else:
                    count = 0                   # flexible array: no size
        t = Type("array", elem.size * count, "%s[%d]" % (elem.name, count), element=elem, count=count)
    else:
        raise LayoutError("DWARF %s is not a type this reader lays out" % tag)
    memo[key] = t
    return t


def _offset(member_die):
    a = member_die.attributes.get("DW_AT_data_member_location")
    if a is None:
        return 0                                # a union's members
    if isinstance(a.value, int):
        return a.value
    # DWARF 2: a location expression DW_OP_plus_uconst ULEB128
    expr = list(a.value)
    if not expr or expr[0] != 0x23:
        raise LayoutError("member %s: offset expression %r not understood" % (_name(member_die), expr))
    value, shift = 0, 0
    for b in expr[1:]:
        value |= (b & 0x7F) << shift
        shift += 7
        if not b & 0x80:
            break
    return value


def _same(a, b):
    if a is b:
        return True
    if (a.kind, a.size, a.signed, a.count) != (b.kind, b.size, b.signed, b.count):
        return False
    if a.kind == "array":
        return _same(a.element, b.element)
    return len(a.members) == len(b.members) and all(
        x.name == y.name and x.offset == y.offset and _same(x.type, y.type)
        for x, y in zip(a.members, b.members))


# ---- values ------------------------------------------------------------------

def scalar(t, raw, offset=0):
    """The int (or float) of a scalar Type at raw[offset:]."""
    b = bytes(raw[offset:offset + t.size])
    if len(b) != t.size:
        raise ValueError("%d bytes for %s (%d bytes)" % (len(b), t.name, t.size))
    if t.kind == "float":
        import struct
        return struct.unpack("<f" if t.size == 4 else "<d", b)[0]
    return int.from_bytes(b, "little", signed=t.signed)


def decode(t, raw):
    """The value of raw (t.size bytes) as Type t: a scalar, bytes, or a flat dict (see above)."""
    raw = bytes(raw)
    if len(raw) != t.size:
        raise ValueError("%d bytes for %s, which is %d" % (len(raw), t.name or t.kind, t.size))
    if t.kind in ("int", "float"):
        return scalar(t, raw)
    if t.kind == "array":
        return _array(t, raw, 0)
    out = {}
    _flatten(t, raw, 0, out)
    return out


def _array(t, raw, off):
    if t.element.size == 1 and t.element.kind == "int":
        return raw[off:off + t.size]
    return [decode(t.element, raw[off + i * t.element.size:off + (i + 1) * t.element.size])
            for i in range(t.count)]


def _flatten(t, raw, base, out):
    for m in t.members:
        off = base + m.offset
        mt = m.type
        if mt.kind in ("struct", "union"):
            _flatten(mt, raw, off, out)
            continue
        if mt.kind == "array" and not (mt.element.size == 1 and mt.element.kind == "int"):
            items = [(m.name + str(i), mt.element, off + i * mt.element.size) for i in range(mt.count)]
        else:
            items = [(m.name, mt, off)]
        for name, it, o in items:
            if name in out:
                raise LayoutError("%s: %r appears twice when flattened" % (t.name, name))
            if it.kind == "array":
                out[name] = _array(it, raw, o)
            elif it.kind in ("struct", "union"):
                sub = {}
                _flatten(it, raw, o, sub)
                out[name] = sub
            else:
                out[name] = scalar(it, raw, o)


_INT_CODES = {1: "b", 2: "h", 4: "i", 8: "q"}


def struct_format(t, through=None):
    """A `struct` format (little-endian, '<...') of t's leading bytes: t itself for a scalar;
    for a struct, its scalar members in order, gaps as padding, up to and including the
    member named `through` (None: all of them).  Returns (format, names): what
    struct.unpack gives, in order."""
    if t.kind in ("int", "float"):
        return "<" + _code(t), [t.name]
    if t.kind != "struct":
        raise LayoutError("%s: no struct format for a %s" % (t.name, t.kind))
    fmt, names, pos = "<", [], 0
    for m in t.members:
        if m.type.kind not in ("int", "float"):
            raise LayoutError("%s.%s is a %s: not a scalar member" % (t.name, m.name, m.type.kind))
        if m.offset > pos:
            fmt += "%dx" % (m.offset - pos)
        fmt += _code(m.type)
        names.append(m.name)
        pos = m.offset + m.type.size
        if m.name == through:
            return fmt, names
    if through is not None:
        t.member(through)                 # the LayoutError that names the members
    return fmt, names


def _code(t):
    if t.kind == "float":
        return "f" if t.size == 4 else "d"
    c = _INT_CODES.get(t.size)
    if c is None:
        raise LayoutError("%s: %d-byte integers have no struct code" % (t.name, t.size))
    return c if t.signed else c.upper()
