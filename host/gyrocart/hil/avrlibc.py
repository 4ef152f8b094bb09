"""The ATmega128 as avr-libc describes it: its register header, where the AVR compiler
finds it on this machine, and the data-space address of an I/O register read from it
(for pokes by the harness's clients, and vector names in the benchmark's reports)."""

import re
import subprocess

from .harness import HarnessError


def m128_header(_found=[]):
    """avr-libc's ATmega128 register header (avr/iom128.h), where the AVR compiler finds it
    on this machine: the header <avr/io.h> includes for -mmcu=atmega128."""
    if not _found:
        try:
            dep = subprocess.run(["avr-gcc", "-mmcu=atmega128", "-M", "-x", "c", "-"],
                                 input="#include <avr/io.h>\n", capture_output=True, text=True)
        except OSError as exc:
            raise HarnessError("avr-gcc: %s (the AVR toolchain; make deps)" % exc.strerror) from None
        paths = [p for p in re.split(r"[\s\\]+", dep.stdout) if p.endswith("/avr/iom128.h")]
        if dep.returncode or not paths:
            raise HarnessError("avr-gcc finds no avr/iom128.h (avr-libc; make deps): %s" % dep.stderr.strip())
        _found.append(paths[0])
    return _found[0]


def io_register(name):
    """Data-space address of an ATmega128 I/O register, from avr-libc's iom128.h."""
    with open(m128_header()) as f:
        text = f.read()
    m = re.search(r"^#define\s+%s\s+_SFR_(IO|MEM)8\((0x[0-9A-Fa-f]+)\)" % re.escape(name), text, re.M)
    if not m:
        raise KeyError(name)
    addr = int(m.group(2), 16)
    return addr + 0x20 if m.group(1) == "IO" else addr
