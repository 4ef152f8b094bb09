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


def fw_objects():
    """The objects the image is linked from (for its indirect calls' targets)."""
    objs = sorted((ROOT / "firmware" / "build" / "obj").rglob("*.o"))
    assert objs, "no firmware objects: run the tests through `make test`"
    return objs


def test_control_interrupt_neither_divides_nor_uses_float(fw_elf):
    """Everything the shipped image's control tick (TIMER0_COMP, vector 15) can call."""
    graph = call_graph(fw_elf, fw_objects())
    assert "__vector_15" in graph, "no TIMER0_COMP handler in the image"
    path = reachable(graph, "__vector_15")
    # the control step (handed to tick_init, called through a pointer) and what it calls
    assert {"app_tick", "cart_tick"} <= path, sorted(path)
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


def _hex_bytes(path):
    """{address: byte} of an Intel HEX file (data, extended segment and linear address records)."""
    image, base = {}, 0
    for n, line in enumerate(path.read_text().split(), 1):
        rec = bytes.fromhex(line[1:])
        assert line[0] == ":" and sum(rec) & 0xFF == 0, "%s:%d: not a valid record" % (path, n)
        count, addr, kind, data = rec[0], int.from_bytes(rec[1:3], "big"), rec[3], rec[4:-1]
        assert len(data) == count, "%s:%d: wrong length" % (path, n)
        if kind == 0:
            image.update((base + addr + i, b) for i, b in enumerate(data))
        elif kind == 2:
            base = int.from_bytes(data, "big") << 4
        elif kind == 4:
            base = int.from_bytes(data, "big") << 16
        elif kind == 1:
            break
    return image


def _elf_flash_bytes(elf):
    """{address: byte} the ELF puts in flash: every loaded segment's file bytes at its load
    (physical) address below avr-gcc's data space (0x800000): .text, and .data's initial
    values.  The program headers as binutils reads them, the bytes from the file."""
    out = subprocess.run(["avr-readelf", "-lW", str(elf)], capture_output=True, text=True, check=True).stdout
    data, image = elf.read_bytes(), {}
    for m in re.finditer(r"^\s*LOAD\s+(0x[0-9a-f]+)\s+0x[0-9a-f]+\s+(0x[0-9a-f]+)\s+(0x[0-9a-f]+)", out, re.M):
        offset, paddr, filesz = (int(g, 16) for g in m.groups())
        if filesz and paddr < 0x800000:
            image.update((paddr + i, b) for i, b in enumerate(data[offset:offset + filesz]))
    return image


def test_hex_is_the_elfs_flash_image_and_fits(fw_elf):
    """What `make flash` writes (gyrocart.hex) is byte for byte what the ELF loads into
    flash - .text and the initial values of .data, nothing else (no EEPROM, fuse or
    signature bytes) - and every byte lies below the build's flash limit.  The build's size
    check reads section sizes off the ELF; it does not look at the file that is flashed
    (an objcopy that keeps only .text, or a stale hex, boots with wrong initial data)."""
    limit = int(re.search(r"^FLASH_LIMIT\s*:=\s*(\d+)", (ROOT / "Makefile").read_text(), re.M).group(1))
    hex_image = _hex_bytes(fw_elf.with_suffix(".hex"))
    elf_image = _elf_flash_bytes(fw_elf)
    assert elf_image and max(elf_image) < limit
    missing = sorted(set(elf_image) - set(hex_image))
    extra = sorted(set(hex_image) - set(elf_image))
    assert not missing, "%d flash bytes of the ELF are not in the hex, from %#x" % (len(missing), missing[0])
    assert not extra, "%d bytes in the hex that the ELF does not put in flash, from %#x" % (len(extra), extra[0])
    differ = [a for a in elf_image if hex_image[a] != elf_image[a]]
    assert not differ, "the hex differs from the ELF at %d addresses, from %#x (stale?)" % (len(differ), differ[0])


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
