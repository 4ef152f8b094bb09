"""The `gyrocart` command.

Each command group lives in its own module with a `register(subparsers)`
function that adds its sub-parser and sets `func` (called with the parsed
arguments, returning an exit status or None).  This file only assembles them
and turns user errors into one-line messages with distinct exit statuses.
"""

import argparse
import importlib
import sys

from . import __version__
from .errors import GyrocartError

# Modules that contribute commands, in the order they appear in --help.
COMMAND_MODULES = [
    "gyrocart.tool",          # the tuner over serial: info, params, set, stream, log, ...
    "gyrocart.model.cli",     # the plant model: analyze, design, simulate, figures
    "gyrocart.hil.cli",       # the simulated cart: sim
]


def build_parser():
    parser = argparse.ArgumentParser(
        prog="gyrocart",
        description="Host toolchain for the gyroscopically stabilized cart.",
    )
    parser.add_argument("--version", action="version", version="gyrocart " + __version__)
    # Connection options of the device commands (PORT also from $GYROCART_PORT).
    from .tool.common import add_global_options
    add_global_options(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        status = args.func(args)
    except GyrocartError as exc:
        print("gyrocart: %s" % exc, file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("gyrocart: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    return 0 if status is None else status


if __name__ == "__main__":
    sys.exit(main())
