"""Data addresses of firmware variables, from the ELF's symbol table (avr-nm).

The HIL watches a few of the firmware's own variables (the tick counter, the
tick's duration, the encoder counts) to lock its steps to the control tick and
to check that the firmware counts what the plant did.  Missing symbols are
simply absent: the HIL then falls back (see runner.py).
"""

import shutil
import subprocess

from ..errors import InputFileError

AVR_DATA_BASE = 0x800000   # avr-gcc places the data space here in the ELF


def data_symbols(elf):
    """{name: (data_address, size)} of the variables in .data/.bss/.noinit."""
    nm = shutil.which("avr-nm")
    if nm is None:
        raise InputFileError("avr-nm not found (Debian package binutils-avr): run `make deps`")
    try:
        text = subprocess.run([nm, "-S", str(elf)], check=True, capture_output=True, text=True).stdout
    except subprocess.CalledProcessError as exc:
        raise InputFileError("%s: avr-nm failed: %s" % (elf, exc.stderr.strip())) from None
    out = {}
    for line in text.splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "bBdD":
            addr, size = int(parts[0], 16), int(parts[1], 16)
            if addr >= AVR_DATA_BASE:
                out[parts[3]] = (addr - AVR_DATA_BASE, size)
    return out
