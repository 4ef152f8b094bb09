"""What the HIL tests and benches use besides the package's one harness client.

The client itself is gyrocart.hil.harness.Harness (re-exported here as Harness):

    with Harness(elf, eeprom="ee.bin", watch=[(addr, n)], pin=False) as h:
        r = h.step(16000, tilt=[(16000, 3.0)], uart=[(0, 0x41)])
        r.alive, r.pins, r.gimbal_high, r.uart, split_watch(r.watch, h.watch) ...

Here: the wire format's names, symbol addresses of the firmware ELF (`symbols(elf)`),
for --watch/pokes, and ATmega128 I/O register addresses from avr-libc's header.
"""

import os
import subprocess

from repo_paths import ROOT  # noqa: E402

HIL_BIN = os.path.join(str(ROOT), "hil", "build", "gyrocart-hil")

# The wire format (hil/hil_proto.h) is written down once on the Python side, in
# the package's harness client.
from gyrocart.hil.harness import Harness, HarnessError, split_watch  # noqa: E402,F401
from gyrocart.hil.harness import (  # noqa: E402,F401
    HELLO, LVL_GIMBAL_THERMAL, LVL_WHEEL_THERMAL, OUT_RESET, OUT_STOPPED, PIN_GIMBAL_BRAKE,
    PIN_GIMBAL_DIR, PIN_STATUS_LED, PIN_WHEEL_BRAKE, PIN_WHEEL_DIR, POKE, SAMPLE, STEP_HDR,
    STEP_OUT, PROTO_VERSION)
from gyrocart.hil.harness import UART_BYTE as UBYTE  # noqa: E402
# avr-libc's register header, where the AVR compiler finds it: the package's.
from gyrocart.hil.avrlibc import m128_header  # noqa: E402,F401
# The ELF's RAM symbols, {name: (data_address, size)}: read once, by the package.
from gyrocart.hil.symbols import data_symbols as symbols  # noqa: E402,F401


def io_register(elf, name):
    """Data-space address of an ATmega128 I/O register, as the ELF's debug information
    gives it (avr-libc's device start-up file describes the registers)."""
    from gyrocart.hil.layouts import load
    return load(elf).address(name)
