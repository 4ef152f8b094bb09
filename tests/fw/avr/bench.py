#!/usr/bin/env python3
"""Cycle counts of the protocol modules as built for the AVR (avr-gcc -Os, the
firmware's flags), measured in simavr.  Not a test: a benchmark to run by hand,
from the repository root:

    .venv/bin/python tests/fw/avr/bench.py

Prints each figure in CPU cycles and microseconds at 16 MHz, and the static RAM
and flash the modules take.
"""

import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[3]
MODULES = ["frame", "params", "storage", "proto"]


def main():
    with tempfile.TemporaryDirectory() as tmp:
        elf = pathlib.Path(tmp) / "bench.elf"
        flags = ["-mmcu=atmega128", "-std=gnu99", "-Os", "-Wall", "-Wextra", "-Werror",
                 "-ffunction-sections", "-fdata-sections", "-DF_CPU=16000000UL", "-I", str(ROOT / "firmware")]
        srcs = [str(ROOT / "tests/fw/avr/bench_main.c")] + [str(ROOT / ("firmware/logic/%s.c" % m)) for m in MODULES]
        subprocess.run(["avr-gcc"] + flags + srcs + ["-Wl,--gc-sections", "-o", str(elf)], check=True)
        run = subprocess.run(["simavr", "-m", "atmega128", "-f", "16000000", str(elf)], capture_output=True,
                             timeout=300)
        out = re.sub(r"\x1b\[[0-9;]*m", "", (run.stdout + run.stderr).decode("ascii", "replace"))
        for name, value in re.findall(r"^(\w+) (\d+)\.?$", out, re.M):
            if name == "end":
                break
            value = int(value)
            if name.endswith("errors") or name.endswith("bytes"):
                print("%-40s %8d" % (name, value))
            else:
                print("%-40s %8d cycles %9.1f us" % (name, value, value / 16.0))
        for m in MODULES:
            obj = pathlib.Path(tmp) / (m + ".o")
            subprocess.run(["avr-gcc"] + flags + ["-fno-common", "-c", str(ROOT / ("firmware/logic/%s.c" % m)),
                                                   "-o", str(obj)], check=True)
            size = subprocess.run(["avr-size", str(obj)], capture_output=True, text=True, check=True).stdout
            text, data, bss = size.splitlines()[1].split()[:3]
            print("%-40s flash %5s B, static RAM %4d B" % (m + ".c", int(text) + int(data), int(data) + int(bss)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
