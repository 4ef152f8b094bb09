#!/usr/bin/env python3
"""Cycle counts of the protocol modules as built for the AVR (avr-gcc -Os, the
firmware's flags), measured in simavr.  Not a test: a benchmark to run by hand,
from the repository root:

    .venv/bin/python tests/firmware/avr/bench.py

Prints each figure in CPU cycles and microseconds at 16 MHz, and the static RAM
and flash the modules take.
"""

import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[3]
MODULES = ["frame", "params", "storage", "proto"]      # as FW_AVR_BENCH_MODULES in tests/tests.mk


def make(*targets):
    """Build with the project's make (tests/tests.mk: the firmware's flags)."""
    subprocess.run(["make", "-s", "--no-print-directory"] + list(targets), cwd=ROOT, check=True)
    return [ROOT / t for t in targets]


def main():
    out = "build/tests/fw-avr-bench/"
    elf, = make(out + "bench.elf")
    run = subprocess.run(["simavr", "-m", "atmega128", "-f", "16000000", str(elf)], capture_output=True,
                         timeout=300)
    text = re.sub(r"\x1b\[[0-9;]*m", "", (run.stdout + run.stderr).decode("ascii", "replace"))
    for name, value in re.findall(r"^(\w+) (\d+)\.?$", text, re.M):
        if name == "end":
            break
        value = int(value)
        if name.endswith("errors") or name.endswith("bytes"):
            print("%-40s %8d" % (name, value))
        else:
            print("%-40s %8d cycles %9.1f us" % (name, value, value / 16.0))
    for m, obj in zip(MODULES, make(*(out + m + ".o" for m in MODULES))):
        size = subprocess.run(["avr-size", str(obj)], capture_output=True, text=True, check=True).stdout
        text_, data, bss = size.splitlines()[1].split()[:3]
        print("%-40s flash %5s B, static RAM %4d B" % (m + ".c", int(text_) + int(data), int(data) + int(bss)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
