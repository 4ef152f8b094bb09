"""gyrocart.hil.symbols, the one reader of the firmware ELF's symbol table, against
known answers on the real ELF: the sizes the C declarations give, and the address the
vector table jumps to."""

import struct
import subprocess

import pytest

from gyrocart.errors import InputFileError
from gyrocart.hil.symbols import AVR_DATA_BASE, data_symbols, functions, names, symbols


def test_data_symbols_sizes_and_addresses(fw_elf):
    d = data_symbols(fw_elf)
    # firmware/drv/tick.c: static volatile uint32_t ticks
    assert d["ticks"][1] == 4
    # linker labels have no size; the harness reads _end's address (stack room)
    assert d["_end"][1] == 0
    every = symbols(fw_elf)
    for name in ("ticks", "params_live", "_end"):
        assert every[name][0] == d[name][0] + AVR_DATA_BASE
    # all of RAM's variables lie in the ATmega128's SRAM, below the end of static data
    for name, (addr, size) in d.items():
        assert 0x100 <= addr and addr + size <= d["_end"][0] + 1 <= 0x1100, name
    # code is not data
    assert "main" in every and "main" not in d


def test_functions_match_the_vector_table(fw_elf, tmp_path):
    """The TIMER0_COMP handler starts where vector 15's JMP in flash points."""
    image = tmp_path / "text.bin"
    subprocess.run(["avr-objcopy", "-O", "binary", "-j", ".text", str(fw_elf), str(image)], check=True)
    w1, w2 = struct.unpack_from("<HH", image.read_bytes(), 15 * 4)
    assert w1 & 0xFE0E == 0x940C, "vector 15 is not a JMP"
    target = 2 * ((((w1 >> 4) & 0x1F) << 17) | ((w1 & 1) << 16) | w2)
    funcs = functions(fw_elf)
    assert funcs == sorted(funcs)
    start, end, _ = next(f for f in funcs if f[2] == "__vector_15")
    assert start == target and end - start == symbols(fw_elf)["__vector_15"][1] > 0
    assert "__vector_15" in names(fw_elf)


def test_missing_elf_is_a_one_line_error(tmp_path):
    missing = tmp_path / "nope.elf"
    with pytest.raises(InputFileError) as e:
        data_symbols(missing)
    msg = str(e.value)
    assert str(missing) in msg and "make firmware" in msg and "\n" not in msg


def test_not_an_elf_is_a_one_line_error(tmp_path):
    bogus = tmp_path / "bogus.elf"
    bogus.write_text("not an ELF\n")
    with pytest.raises(InputFileError) as e:
        functions(bogus)
    assert str(bogus) in str(e.value) and "avr-nm failed" in str(e.value) and "\n" not in str(e.value)
