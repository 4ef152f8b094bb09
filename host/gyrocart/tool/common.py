"""What every device command shares: the port options, opening the cart,
progress messages and --json output."""

import argparse
import json
import os
import sys

from ..device import Cart
from ..device.errors import VerifyFailed
from ..device.serial_link import DEFAULT_BAUD
from ..errors import UsageError
from ..optvalues import positive

PORT_ENV = "GYROCART_PORT"
BAUD_ENV = "GYROCART_BAUD"
MAX_BAUD = 10000000       # above any UART's; a larger number overflows the serial driver's


def baud_rate(text):
    """--baud (argparse type): a whole number 1..MAX_BAUD."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError("not a whole number: %r" % text) from None
    if not 1 <= v <= MAX_BAUD:
        raise argparse.ArgumentTypeError("a baud rate is 1..%d, got %s" % (MAX_BAUD, text))
    return v


def device_options():
    """Parent parser of `gyrocart` and of the device commands: the global options
    go before or after the command (`gyrocart --json info`, `gyrocart info --json`).  SUPPRESS keeps a global value
    given before the command from being overwritten by a default."""
    p = argparse.ArgumentParser(add_help=False)
    g = p.add_argument_group("connection")
    g.add_argument("--port", default=argparse.SUPPRESS,
                   help="serial port (default: $%s)" % PORT_ENV)
    g.add_argument("--baud", type=baud_rate, default=argparse.SUPPRESS,
                   help="baud rate (default: $%s or %d)" % (BAUD_ENV, DEFAULT_BAUD))
    g.add_argument("--timeout", type=positive, default=argparse.SUPPRESS,
                   help="seconds to wait for each reply before resending (default 0.1)")
    g.add_argument("--retries", type=int, default=argparse.SUPPRESS,
                   help="resends after the first attempt (default 3)")
    g.add_argument("--json", action="store_true", default=argparse.SUPPRESS,
                   help="print machine-readable JSON instead of text")
    return p


def port_and_baud(args):
    port = getattr(args, "port", None) or os.environ.get(PORT_ENV)
    if not port:
        raise UsageError("no port: give --port PORT or set %s" % PORT_ENV)
    baud = getattr(args, "baud", None)
    if baud is None:
        text = os.environ.get(BAUD_ENV)
        try:
            baud = int(text) if text else DEFAULT_BAUD
        except ValueError:
            raise UsageError("%s=%r is not a baud rate" % (BAUD_ENV, text)) from None
    if not 1 <= baud <= MAX_BAUD:
        raise UsageError("%s=%s: a baud rate is 1..%d" % (BAUD_ENV, baud, MAX_BAUD))
    return port, baud


# What --duration means in every command: the cart's own time.
DURATION_HELP = ("stop after S seconds of the cart's own time (its control ticks: the wall "
                 "clock on a real cart, X times it on `gyrocart sim --pty --speed X`)")


def cart_ticks(cart, seconds):
    """Control ticks in `seconds` of the cart's time (None stays None)."""
    if seconds is None:
        return None
    return max(1, int(round(seconds * (cart.identity().control_hz or 1000))))


from ..progress import progress, progress_enabled  # noqa: E402,F401  (every command's)


def open_cart(args):
    """Connect to the cart named by the options (handshake included)."""
    port, baud = port_and_baud(args)
    kw = {}
    if getattr(args, "timeout", None) is not None:
        kw["timeout"] = args.timeout        # checked by its type (optvalues.positive)
    if getattr(args, "retries", None) is not None:
        if not 0 <= args.retries <= 20:
            raise UsageError("--retries must be 0..20")
        kw["retries"] = args.retries
    return Cart(port, baud, progress=progress, **kw)


def wants_json(args):
    return bool(getattr(args, "json", False))


def emit_json(obj):
    json.dump(obj, sys.stdout, indent=2, sort_keys=False)
    sys.stdout.write("\n")


def warn(text):
    print("gyrocart: warning: " + text, file=sys.stderr)


def table(rows, headers):
    """Plain-text table with columns padded to their widest cell."""
    cells = [list(map(str, headers))] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def encoders(cart):
    """The cart's encoder scales from its own parameters (device.units.Encoders);
    warns once when the firmware is too old to describe the tilt encoder."""
    from ..device.units import ENCODER_PARAMS, Encoders, TILT_CPR_FALLBACK
    have = [n for n in ENCODER_PARAMS if n in cart.params().by_name]
    enc = Encoders.from_params(cart.get(have) if have else {})
    if not enc.tilt_from_firmware:
        warn("this firmware has no tilt_cpr parameter: assuming %d tilt counts per revolution"
             % TILT_CPR_FALLBACK)
    return enc


def push_verified(cart, assigns, what, result, save=False):
    """Push [(ParamInfo, raw)] in one atomic set, read them back, save if asked; marks
    result["pushed"] / result["saved"].  VerifyFailed when the cart holds other values."""
    cart.set_raw(assigns)
    back = cart.get_raw([p for p, _ in assigns])
    if back != [raw for _, raw in assigns]:
        raise VerifyFailed("read-back differs from the %s pushed: %s" % (what, back))
    result["pushed"] = True
    if save:
        cart.save()
        result["saved"] = True
