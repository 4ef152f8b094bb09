"""Integer constants of the firmware read from its own headers (firmware/board.h, the one
pin map, config.h, logic/*.h), so the simulated board, the reliability checks and the
tests cannot disagree with the firmware: `#define NAME <integer>` by name (the
current-sense shunt and amplifier gain, the thermal debounce, the supervisor's fault
bits, for example).  The one reader of firmware constants outside firmware/tools
(which expands board.h's X-macros with the C preprocessor, without this package)."""

import functools
import os
import re
from collections import namedtuple

from ..errors import InputFileError


def firmware_dir():
    from .harness import repo_root
    return os.path.join(repo_root(), "firmware")


def board_h_path():
    return os.path.join(firmware_dir(), "board.h")


def define(name, header=None):
    """The value of `#define NAME <integer>` (decimal or 0x hex, a trailing u/U/l/L allowed)
    in `header`: a path, or one relative to firmware/ ("config.h", "logic/angles.h");
    board.h when None."""
    path = os.fspath(header) if header else board_h_path()
    if not os.path.isabs(path):
        path = os.path.join(firmware_dir(), path)
    try:
        text = open(path).read()
    except OSError as e:
        raise InputFileError("%s: %s" % (path, e.strerror)) from None
    m = re.search(r"^[ \t]*#[ \t]*define[ \t]+%s[ \t]+\(?(0[xX][0-9A-Fa-f]+|\d+)[uUlL]*\)?(?![\w.])"
                  % re.escape(name), text, re.M)
    if not m:
        raise InputFileError("%s: no integer #define %s" % (path, name))
    v = m.group(1)
    return int(v, 16) if v[:2] in ("0x", "0X") else int(v)


Clock = namedtuple("Clock", "f_cpu control_hz tick")


@functools.lru_cache(maxsize=None)
def clock():
    """Clock(f_cpu, control_hz, tick): the crystal (board.h BOARD_F_CPU_HZ), the control
    rate (config.h CONTROL_HZ) and the cycles per control tick, their quotient (whole: the
    firmware's build checks it, drv/tick.c).  The harness and the firmware's HELLO report
    the same f_cpu; the tests check that they do."""
    f_cpu, hz = define("BOARD_F_CPU_HZ"), define("CONTROL_HZ", "config.h")
    if not hz or f_cpu % hz:
        raise InputFileError("%s: CONTROL_HZ %d does not divide BOARD_F_CPU_HZ %d"
                             % (firmware_dir(), hz, f_cpu))
    return Clock(f_cpu, hz, f_cpu // hz)


def sense_mv_per_a(path=None):
    """Current-sense voltage at the ADC pin per ampere of bridge current: the shunt on the
    LMD18201's pin 7 (BOARD_SENSE_MOHM) times the amplifier's gain (BOARD_SENSE_GAIN)."""
    return define("BOARD_SENSE_MOHM", path) * define("BOARD_SENSE_GAIN", path) / 1.0
