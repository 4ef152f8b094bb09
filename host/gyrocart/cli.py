"""The `gyrocart` command.

Each command group lives in its own module with a `register(subparsers)`
function that adds its sub-parser and sets `func` (called with the parsed
arguments, returning an exit status or None).  This file only assembles them
and turns user errors into one-line messages with the exit statuses of the
one table (gyrocart.exits).
"""

import argparse
import importlib
import re
import sys

from . import __version__, exits
from .errors import GyrocartError

# Modules that contribute commands, in the order they appear in --help.
COMMAND_MODULES = [
    "gyrocart.tool",          # the tuner over serial: info, params, set, stream, log, ...
    "gyrocart.model.cli",     # the plant model: analyze, design, simulate, figures
    "gyrocart.hil.cli",       # the simulated cart: sim
    "gyrocart.campaign.cli",  # robustness campaigns over the cart's uncertainty
    "gyrocart.identify.cli",  # identification: measure the cart, write its cart file
]

# A value that begins with '-' and a digit or a point: a negative number, or a list
# of them (`--poles -60,-8,-6+3j,-6-3j`, `--psidot -1e-3`), which argparse would
# otherwise take for an option.
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def build_parser():
    # The connection options of the device commands (PORT also from $GYROCART_PORT),
    # before the command; the commands take the same ones after it.
    from .tool.common import device_options
    parser = argparse.ArgumentParser(
        prog="gyrocart",
        description="Host toolchain for the gyroscopically stabilized cart.",
        epilog="example:\n  gyrocart --port /dev/ttyUSB0 info\n  gyrocart sim --pty\n"
               "Exit statuses: docs/usage.md (one table for every command).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        parents=[device_options()],
    )
    parser.add_argument("--version", action="version", version="gyrocart " + __version__)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def attach_negative_values(argv):
    """['--poles', '-60,-8'] -> ['--poles=-60,-8']: an option's value that starts
    with a minus sign is given to the option (none of gyrocart's options looks
    like a number, so nothing else can be meant)."""
    out = []
    for word in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_VALUE.match(word):
            out[-1] = out[-1] + "=" + word
        else:
            out.append(word)
    return out


def main(argv=None):
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parser.parse_args(attach_negative_values(argv))
    if not getattr(args, "func", None):
        parser.error("no command given (`gyrocart --help` lists them)")
    try:
        status = args.func(args)
    except GyrocartError as exc:
        print("gyrocart: %s" % exc, file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("gyrocart: interrupted", file=sys.stderr)
        return exits.INTERRUPTED
    except BrokenPipeError:
        return exits.OK
    return exits.OK if status is None else status


if __name__ == "__main__":
    sys.exit(main())
