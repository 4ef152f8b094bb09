"""The AVR build against the shared vectors: avr-libc's real _crc_xmodem_update
(the host tests use a C stand-in) and the avr-gcc build of firmware/logic/frame.c,
run in simavr (tests/firmware/avr/vectors_main.c prints the results on USART0)."""

import re
import shutil
import subprocess

import pytest

from repo_paths import ROOT, make

VECTORS = ROOT / "tests" / "vectors"


def rows(name):
    for line in (VECTORS / name).read_text().splitlines():
        if line and not line.startswith("#"):
            yield line.split()


def unhex(s):
    return b"" if s == "-" else bytes.fromhex(s)


def c_bytes(data):
    return "".join(", 0x%02x" % b for b in data)


def test_avr_crc_and_frames_match_vectors(tmp_path):
    for tool in ("avr-gcc", "simavr"):
        if not shutil.which(tool):
            pytest.fail("%s is missing: run the tests through `make test` (make deps)" % tool)
    crcs = list(rows("crc16.txt"))
    frames = list(rows("frames.txt"))
    header = ["#define CRC_VECTORS(X) \\"]
    header += ["    X(%d%s) \\" % (k, c_bytes(unhex(d))) for k, (d, _) in enumerate(crcs)]
    header += ["", "#define FRAME_VECTORS(X) \\"]
    header += ["    X(0x%s, 0x%s%s) \\" % (t, s, c_bytes(unhex(p))) for t, s, p, _ in frames]
    (tmp_path / "vectors_data.h").write_text("\n".join(header) + "\n\n")
    elf = tmp_path / "vectors.elf"
    make("avr-probe", ELF=elf, INC=tmp_path,
         SRCS="%s %s" % (ROOT / "tests" / "firmware" / "avr" / "vectors_main.c", ROOT / "firmware" / "logic" / "frame.c"))
    run = subprocess.run(["simavr", "-m", "atmega128", "-f", "16000000", str(elf)], capture_output=True,
                         timeout=120)
    out = re.sub(r"\x1b\[[0-9;]*m", "", (run.stdout + run.stderr).decode("ascii", "replace"))
    assert "end" in out, out[-2000:]
    got_crc = re.findall(r"crc ([0-9a-f]{4})", out)
    got_frames = re.findall(r"frame ([0-9a-f]+)", out)
    assert got_crc == [c for _, c in crcs]
    assert got_frames == [f for _, _, _, f in frames]
