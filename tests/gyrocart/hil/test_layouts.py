"""gyrocart.hil.layouts reads memory layouts from an ELF's debug information.

The truth here is the compiler's own: a probe program states offsetof()/sizeof() of its
structs and the address of an I/O register in a flash table, built with the firmware's
flags, and the reader must find the same numbers in the DWARF.  On the firmware itself,
every RAM variable's type must have the size its symbol has.
"""

import struct

import pytest

from gyrocart.errors import InputFileError
from gyrocart.hil import layouts
from gyrocart.hil.elfsections import section_bytes
from gyrocart.hil.symbols import data_symbols, symbols
from repo_paths import make

PROBE = r"""
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <avr/io.h>

enum mode { M_NEG = -1, M_POS = 1 };
struct inner { int8_t a; uint16_t b; };
struct outer {
    uint8_t x;
    struct inner in;
    int16_t arr[3];
    uint8_t bytes[5];
    enum mode mode;
    volatile uint32_t *p;
    bool flag;
    int32_t last;
};
struct outer probe_var;
static volatile uint16_t probe_static;

/* what the compiler says, for the test to compare */
const uint8_t probe_layout[] = {
    offsetof(struct outer, x), offsetof(struct outer, in),
    offsetof(struct outer, in) + offsetof(struct inner, b), offsetof(struct outer, arr),
    offsetof(struct outer, bytes), offsetof(struct outer, mode), offsetof(struct outer, p),
    offsetof(struct outer, flag), offsetof(struct outer, last), sizeof(struct outer),
    sizeof(enum mode), sizeof(probe_static),
};
volatile const uint16_t probe_tccr0 = (uint16_t)&TCCR0;

int main(void)
{
    for (uint8_t i = 0; i < sizeof probe_layout; i++)   /* referenced: kept by --gc-sections */
        probe_var.x += probe_layout[i];
    probe_static = probe_tccr0;
    for (;;) {
    }
}
"""


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    d = tmp_path_factory.mktemp("layouts")
    src = d / "probe.c"
    src.write_text(PROBE)
    elf = d / "probe.elf"
    make("avr-probe", ELF=elf, SRCS=src)
    syms = symbols(elf)

    def flash(name):
        addr, size = syms[name]
        return section_bytes(elf, addr, size)

    return elf, flash("probe_layout"), struct.unpack("<H", flash("probe_tccr0"))[0]


def test_offsets_and_sizes_are_the_compilers(probe):
    elf, said, tccr0 = probe
    lay = layouts.load(elf)
    paths = ["probe_var.x", "probe_var.in", "probe_var.in.b", "probe_var.arr", "probe_var.bytes",
             "probe_var.mode", "probe_var.p", "probe_var.flag", "probe_var.last"]
    assert [lay.member(p)[0] for p in paths] == list(said[:9])
    assert lay.variable("probe_var").size == said[9]
    assert lay.member("probe_var.mode")[1].size == said[10]
    assert lay.variable("probe_static").size == said[11]     # a file-static, through volatile
    assert lay.struct("inner").member("b").offset == said[2] - said[1]
    assert lay.address("TCCR0") == tccr0 == 0x53
    assert lay.address("probe_var") == data_symbols(elf)["probe_var"][0]


def test_decode_flattens_with_signs(probe):
    elf, said, _ = probe
    t = layouts.load(elf).variable("probe_var")
    raw = bytearray(t.size)
    off = dict(zip("x in b arr bytes mode p flag last".split(), said))
    struct.pack_into("<B", raw, off["x"], 200)
    struct.pack_into("<b", raw, off["in"], -3)
    struct.pack_into("<H", raw, off["b"], 0xBEEF)
    struct.pack_into("<hhh", raw, off["arr"], -1, 2, -30000)
    raw[off["bytes"]:off["bytes"] + 5] = b"\x01\x02\x03\x04\xff"
    struct.pack_into("<h", raw, off["mode"], -1)
    struct.pack_into("<H", raw, off["p"], 0x1234)
    struct.pack_into("<B", raw, off["flag"], 1)
    struct.pack_into("<i", raw, off["last"], -123456)
    assert layouts.decode(t, raw) == {"x": 200, "a": -3, "b": 0xBEEF, "arr0": -1, "arr1": 2,
                                      "arr2": -30000, "bytes": b"\x01\x02\x03\x04\xff", "mode": -1,
                                      "p": 0x1234, "flag": 1, "last": -123456}
    inner = layouts.load(elf).struct("inner")
    fmt, names = layouts.struct_format(inner)
    assert names == ["a", "b"]
    assert struct.unpack(fmt, bytes(raw[off["in"]:off["in"] + inner.size])) == (-3, 0xBEEF)
    assert layouts.struct_format(inner, "a") == ("<b", ["a"])
    with pytest.raises(layouts.LayoutError, match="not a scalar member"):
        layouts.struct_format(t)


def test_every_firmware_variable_has_its_symbols_size(fw_elf):
    lay = layouts.load(fw_elf)
    checked = 0
    for name, (_, size) in data_symbols(fw_elf).items():
        if size and name in lay:
            assert lay.variable(name).size == size, name
            checked += 1
    assert checked > 20


def test_unknown_names_and_files(fw_elf, tmp_path):
    lay = layouts.load(fw_elf)
    with pytest.raises(layouts.LayoutError, match="no variable 'no_such_var'"):
        lay.variable("no_such_var")
    with pytest.raises(layouts.LayoutError, match="has no member 'nope'"):
        lay.member("tick_in.nope")
    with pytest.raises(InputFileError, match="cannot read the firmware ELF"):
        layouts.load(tmp_path / "missing.elf")
    bad = tmp_path / "bad.elf"
    bad.write_bytes(b"not an elf at all")
    with pytest.raises(InputFileError, match="not a readable ELF"):
        layouts.load(bad)
