"""Builds of the benchmark's own programs (under bench/build/, never part of the firmware).

- tracer(): hil/hil.c, edges.c, m128_regs.c unmodified plus bench/trace/*.c, linked with
  --wrap=avr_load_firmware: the HIL harness with the cycle tracer (bench/trace/hil_trace.c);
- float_elf(): the firmware with firmware/logic/control.c replaced by
  bench/float/control_float.c, built with the firmware's own flags (`make fw-vars`).
"""

import glob
import os
import re
import subprocess

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "bench", "build")


def _pkg(*args):
    return subprocess.run(["pkg-config"] + list(args) + ["simavr"], capture_output=True, text=True,
                          check=True).stdout.split()


def _newer(target, sources):
    return os.path.exists(target) and all(os.path.getmtime(target) >= os.path.getmtime(s) for s in sources)


def tracer():
    os.makedirs(OUT, exist_ok=True)
    exe = os.path.join(OUT, "gyrocart-hil-trace")
    # every C file of the harness (as hil/hil.mk builds it), plus the tracer
    srcs = sorted(glob.glob(os.path.join(ROOT, "hil", "*.c"))) + \
        [os.path.join(ROOT, p) for p in ("bench/trace/hil_trace.c", "bench/trace/avr_regs.c")]
    hdrs = sorted(glob.glob(os.path.join(ROOT, "hil", "*.h"))) + \
        [os.path.join(ROOT, p) for p in ("bench/trace/avr_regs.h", "firmware/board.h")]
    if _newer(exe, srcs + hdrs):
        return exe
    cflags = ["-std=c11", "-O2", "-g", "-Wall", "-Wextra", "-Werror", "-I" + os.path.join(ROOT, "firmware"),
              "-I" + os.path.join(ROOT, "hil"), "-I" + os.path.join(ROOT, "bench", "trace")]
    cflags += _pkg("--cflags") + ["-idirafter", "/usr/lib/avr/include"]
    subprocess.run(["gcc"] + cflags + srcs + ["-Wl,--wrap=avr_load_firmware", "-o", exe] +
                   _pkg("--libs", "--static") + ["-lelf", "-lm"], check=True)
    return exe


def fw_vars():
    out = subprocess.run(["make", "-s", "fw-vars"], cwd=ROOT, capture_output=True, text=True,
                         check=True).stdout
    v = dict(re.findall(r"^(\w+)=(.*)$", out, re.M))
    return v


def float_elf():
    v = fw_vars()
    d = os.path.join(OUT, "float")
    os.makedirs(d, exist_ok=True)
    elf = os.path.join(d, "gyrocart-float.elf")
    srcs = [s for s in v["FW_SRCS"].split() if s != "firmware/logic/control.c"]
    if len(srcs) == len(v["FW_SRCS"].split()):
        raise RuntimeError("FW_SRCS has no firmware/logic/control.c to replace")
    srcs = [os.path.join(ROOT, s) for s in srcs] + [os.path.join(ROOT, "bench", "float", "control_float.c")]
    mcu = "-mmcu=" + v["MCU"]
    cflags = [mcu] + v["FW_CFLAGS"].split() + ["-g", "-I" + os.path.join(ROOT, "firmware"),
                                              "-I" + os.path.join(ROOT, "firmware", "build")]
    objs = []
    for s in srcs:
        o = os.path.join(d, os.path.basename(os.path.dirname(s)) + "_" + os.path.basename(s)[:-2] + ".o")
        subprocess.run(["avr-gcc"] + cflags + ["-c", s, "-o", o], check=True)
        objs.append(o)
    subprocess.run(["avr-gcc", mcu] + v["FW_LDFLAGS"].split() + objs + ["-o", elf], check=True)
    return elf
