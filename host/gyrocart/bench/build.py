"""Builds of the benchmark's own programs (under bench/build/, never part of the firmware),
done by make (bench/bench.mk) with the Makefile's flags:

- tracer(): the HIL harness unmodified plus bench/trace/*.c, linked with
  --wrap=avr_load_firmware: the harness with the cycle tracer (bench/trace/hil_trace.c);
- float_elf(): the firmware with firmware/logic/control.c replaced by
  bench/float/control_float.c, built with the firmware's own flags.
"""

import os
import subprocess

from gyrocart.hil.harness import repo_root

ROOT = repo_root()          # the checkout: the benchmark builds and runs its firmware
OUT = os.path.join(ROOT, "bench", "build")


def make(target):
    """Bring TARGET (a path relative to the repository) up to date; returns its path."""
    r = subprocess.run(["make", "-s", "--no-print-directory", target], cwd=ROOT,
                       capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError("make %s failed:\n%s%s" % (target, r.stdout, r.stderr[-4000:]))
    return os.path.join(ROOT, target)


def tracer():
    return make("bench/build/gyrocart-hil-trace")


def float_elf():
    return make("bench/build/float/gyrocart-float.elf")
