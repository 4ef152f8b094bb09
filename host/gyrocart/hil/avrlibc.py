"""avr-libc's ATmega128 register header, where the AVR compiler finds it on this machine
(the benchmark names interrupt vectors from it).  Register addresses come from the ELF's
debug information instead (gyrocart.hil.layouts)."""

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

