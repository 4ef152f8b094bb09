"""Checks of the built firmware image itself (firmware/build/gyrocart.elf)."""

import re
import struct
import subprocess

from avr_callgraph import FORBIDDEN, call_graph, reachable
from gyrocart.hil.symbols import symbols
from repo_paths import ROOT, make

# avr-libc / libgcc soft-float entry points: none may be linked.
SOFT_FLOAT = re.compile(r"^__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|un)[sd]f[23]$|"
                        r"^__(fix|fixuns)[sd]f[sd]i$|^__float(un)?[sd]i[sd]f$|"
                        r"^__fp_|^(sin|cos|tan|sqrt|exp|log|pow|atan2?|floor|ceil|fabs|ldexp|frexp)f?$")


def test_no_soft_float(fw_elf):
    linked = sorted(name for name in symbols(fw_elf) if SOFT_FLOAT.search(name))
    assert linked == [], "soft-float routines linked into the firmware: %s" % linked


def test_soft_float_pattern_catches_float_code(tmp_path):
    """The check above can fail: a file that uses float links symbols it flags."""
    src = tmp_path / "f.c"
    src.write_text("volatile float a = 1.5f, b = 2.5f; volatile long r;\n"
                   "int main(void) { r = (long)(a * b + a / b); return 0; }\n")
    elf = tmp_path / "f.elf"
    make("avr-probe", ELF=elf, SRCS=src)
    assert any(SOFT_FLOAT.search(name) for name in symbols(elf))


def test_control_interrupt_neither_divides_nor_uses_float(fw_elf):
    """Everything the shipped image's control tick (TIMER0_COMP, vector 15) can call."""
    graph = call_graph(fw_elf)
    assert "__vector_15" in graph, "no TIMER0_COMP handler in the image"
    path = reachable(graph, "__vector_15")
    assert "app_tick" in path or any("cart_tick" in f for f in path) or len(path) > 3, path
    bad = sorted(f for f in path if FORBIDDEN.search(f))
    assert not bad, "the control interrupt reaches %s" % bad
    # the checker itself: start-up configuration does divide
    assert any(FORBIDDEN.search(f) for f in reachable(graph, "main"))


def test_identity_record(fw_elf, tmp_path):
    """The image carries its version from git and a build id, in flash."""
    syms = symbols(fw_elf)
    assert "fw_identity" in syms, "identity record dropped by the linker"
    addr = syms["fw_identity"][0]
    image = tmp_path / "flash.bin"
    subprocess.run(["avr-objcopy", "-O", "binary", "-j", ".text", "-j", ".data", str(fw_elf), str(image)], check=True)
    flash = image.read_bytes()
    magic, build_id = struct.unpack_from("<II", flash, addr)
    assert magic == 0x47594331
    version = flash[addr + 8: addr + 32].split(b"\0")[0].decode()
    header = (ROOT / "firmware" / "build" / "version.h").read_text()
    assert '"%s"' % version in header
    assert "0x%08xUL" % build_id in header
    described = subprocess.run(["git", "describe", "--always", "--dirty", "--tags"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
    if described:
        assert version == described[:23]


def test_size_within_limits(fw_elf):
    out = subprocess.run(["avr-size", "-A", str(fw_elf)], capture_output=True, text=True, check=True).stdout
    sec = {p[0]: int(p[1]) for p in (l.split() for l in out.splitlines()) if len(p) >= 2 and p[0].startswith(".") and p[1].isdigit()}
    flash = sec.get(".text", 0) + sec.get(".data", 0)
    ram = sec.get(".data", 0) + sec.get(".bss", 0) + sec.get(".noinit", 0)
    assert flash <= 65536
    assert ram <= 3072


def test_make_flash_command():
    out = subprocess.run(["make", "-n", "--no-print-directory", "flash"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert "avrdude -p m128 -c avrispmkII -P usb -U flash:w:firmware/build/gyrocart.hex:i" in out
    out = subprocess.run(["make", "-n", "--no-print-directory", "flash", "PROGRAMMER=usbasp", "PORT=/dev/ttyUSB0"],
                         cwd=ROOT, capture_output=True, text=True, check=True).stdout
    assert "avrdude -p m128 -c usbasp -P /dev/ttyUSB0 -U flash:w:" in out


def test_make_fuses_command():
    out = subprocess.run(["make", "-n", "--no-print-directory", "fuses"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    assert "-U lfuse:w:0x1F:m -U hfuse:w:0xC7:m -U efuse:w:0xFF:m" in out


def test_deps_are_stamped():
    """A second `make deps` has nothing to do (its stamps are current)."""
    proc = subprocess.run(["make", "-q", "deps"], cwd=ROOT)
    assert proc.returncode == 0


def test_pin_table_is_generated():
    gen = subprocess.run(["python3", str(ROOT / "firmware" / "tools" / "board_table.py")],
                         capture_output=True, text=True, check=True).stdout
    assert (ROOT / "docs" / "pins.md").read_text() == gen, "docs/pins.md is stale: run `make docs`"
