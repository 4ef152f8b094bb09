#!/usr/bin/env python3
"""Regenerate the generated blocks of docs/hardware.md.

docs/hardware.md is prose written by hand with blocks between
    <!-- generated: NAME (firmware/tools/hardware_doc.py) -->
    <!-- end generated -->
that this script rewrites:
  wiring  the wiring table: every signal of firmware/board.h's BOARD_SIGNALS with
          where it goes (BOARD_WIRING; the parts column written from its pull, resistor
          and note fields), the current-sense channels and the clock/serial
          constants - expanded by the C preprocessor (board_table.signals), so the
          guide cannot drift from the pins the firmware uses;
  fuses   the fuse bytes and their meaning, copied from firmware/fuses.mk (whose
          comments tests/firmware/avr/test_fuses.py checks bit by bit).

    hardware_doc.py DOC           rewrite DOC in place (`make docs`)
    hardware_doc.py --check DOC   exit 1 if DOC differs from what it would write
A test (tests/firmware/tools/test_hardware_doc.py) checks the committed file is current.
"""

import os
import re
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import board_table  # noqa: E402

FIRMWARE = os.path.dirname(HERE)
BEGIN = "<!-- generated: %s (firmware/tools/hardware_doc.py) -->"
END = "<!-- end generated -->"

WIRING_PROBE = r"""
#include "board.h"
#define W(name, dev, pin, pull, resistor, note) @@ name | dev | pin | pull | resistor | note
BOARD_WIRING(W)
"""
RAIL = {"PULL_5V": "5 V", "PULL_GND": "GND"}


def parts_text(pull, resistor, note):
    """The parts column of the wiring table from a BOARD_WIRING row's structured pull:
    "10 kohm to 5 V (high in reset: coast)", "1 kohm in series ...", "-" for nothing."""
    if pull == "PULL_NONE":
        if resistor:
            raise SystemExit("board.h: BOARD_WIRING: a resistor %r with PULL_NONE" % resistor)
        return note or "-"
    if pull not in RAIL or not resistor:
        raise SystemExit("board.h: BOARD_WIRING: pull %r with resistor %r (want PULL_5V, "
                         "PULL_GND or PULL_NONE, a value with a pull)" % (pull, resistor))
    return " ".join(filter(None, ("%s to %s" % (resistor, RAIL[pull]), note)))


def wiring_map(cc="gcc"):
    out = subprocess.run([cc, "-E", "-P", "-I", FIRMWARE, "-x", "c", "-"], input=WIRING_PROBE,
                         capture_output=True, text=True, check=True).stdout
    m = {}
    for line in out.replace("@@", "\n@@").splitlines():
        line = line.strip()
        if line.startswith("@@"):
            name, dev, pin, pull, resistor, note = [f.strip().strip('"') for f in line[2:].split("|")]
            m[name] = (dev, pin, parts_text(pull, resistor, note))
    return m


def wiring_block():
    rows, extra = board_table.signals()
    where = wiring_map()
    missing = [r[0] for r in rows if r[0] not in where]
    if missing:
        raise SystemExit("board.h: BOARD_WIRING has no entry for %s" % ", ".join(missing))
    lines = ["| signal | ATmega128 pin | dir | function | goes to | device pin | parts on the line | what it is |",
             "|---|---|---|---|---|---|---|---|"]
    for name, pin, direction, func, desc in rows:
        dev, dpin, parts = where[name]
        lines.append("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
            name, pin, direction.lower(), func, dev, dpin, parts, desc))
    adc = [re.sub(r"[^0-9]", "", v) for v in extra["ADC"]]
    clk = [re.sub(r"[^0-9]", "", v) for v in extra["CLK"]]
    mohm, gain = int(adc[2]), int(adc[3])
    mv_per_a = mohm * gain
    for sig, ch, dev in (("GIMBAL_CURRENT", adc[0], "gimbal"), ("WHEEL_CURRENT", adc[1], "flywheel")):
        lines.append("| %s | PF%s | in | ADC%s | %s LMD18201 | 7 POWER GROUND/SENSE | "
                     "%d mohm shunt from pin 7 to power ground; amplifier gain %d, RC low-pass | "
                     "bridge ground-return current: %d mV per A at the pin |"
                     % (sig, ch, ch, dev, mohm, gain, mv_per_a))
    lines += ["",
              "Clock %s Hz (crystal); host serial %s baud 8N1 on USART0; PWM %s Hz on Timer1. "
              "Current sense `BOARD_SENSE_MOHM` = %d mohm x `BOARD_SENSE_GAIN` = %d: %d mV per A, "
              "so the ADC (5 V reference) reads up to %.1f A." % (
                  clk[0], clk[1], clk[2], mohm, gain, mv_per_a, 5000.0 / mv_per_a)]
    return "\n".join(lines)


def fuses_block():
    text = open(os.path.join(FIRMWARE, "fuses.mk")).read()
    comments = [ln[2:] if ln.startswith("# ") else ln[1:] for ln in text.splitlines()
                if ln.startswith("#")]
    values = dict(re.findall(r"^(LFUSE|HFUSE|EFUSE)\s*:=\s*(0x[0-9A-Fa-f]+)", text, re.M))
    lines = ["Low fuse %s, high fuse %s, extended fuse %s (`make fuses` writes them). From "
             "firmware/fuses.mk:" % (values["LFUSE"], values["HFUSE"], values["EFUSE"]), "", "```"]
    lines += comments
    lines.append("```")
    return "\n".join(lines)


BLOCKS = {"wiring": wiring_block, "fuses": fuses_block}


def render(doc_text):
    out = doc_text
    for name, make in BLOCKS.items():
        begin = BEGIN % name
        pat = re.compile(re.escape(begin) + r"\n.*?" + re.escape(END), re.S)
        if not pat.search(out):
            raise SystemExit("docs/hardware.md has no block %r" % begin)
        body = make()
        out = pat.sub(lambda _m: begin + "\n" + body + "\n" + END, out)
    return out


def main(argv):
    check = "--check" in argv
    paths = [a for a in argv if a != "--check"]
    if len(paths) != 1:
        raise SystemExit("usage: hardware_doc.py [--check] docs/hardware.md")
    path = paths[0]
    old = open(path).read()
    new = render(old)
    if check:
        if new != old:
            print("%s is stale: run `make docs`" % path, file=sys.stderr)
            return 1
        return 0
    if new != old:
        with open(path + ".tmp", "w") as f:
            f.write(new)
        os.replace(path + ".tmp", path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
