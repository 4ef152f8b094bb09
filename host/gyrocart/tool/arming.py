"""`gyrocart arm|disarm|clear-fault` and `gyrocart status` (a live one-line view)."""

import dataclasses
import json
import sys
import time

from ..device import units
from ..errors import UsageError
from .common import device_options, emit_json, open_cart, wants_json

STATUS_RATE_HZ = 20


def register(sub):
    for name, method, helptext in (("arm", "arm", "arm the controller (flywheel spin-up, balance)"),
                                   ("disarm", "disarm", "disarm the controller"),
                                   ("clear-fault", "clear_fault", "clear a latched fault")):
        p = sub.add_parser(name, parents=[device_options()], help=helptext)
        p.set_defaults(func=run_arm, method=method)
    p = sub.add_parser("status", parents=[device_options()],
                       help="live one-line view: state, phi, alpha, flywheel speed, faults")
    p.add_argument("--once", action="store_true", help="print one line and exit")
    p.add_argument("--duration", type=float, metavar="S", help="stop after S seconds")
    p.set_defaults(func=run_status)


def run_arm(args):
    with open_cart(args) as cart:
        state = getattr(cart, args.method)()
    if wants_json(args):
        emit_json({"done": args.method, "state": state})
    else:
        print("%s: accepted, state %d" % (args.method.replace("_", "-"), state))
    return 0


def status_line(sample, cpr, lost):
    return ("state %3d  phi %+7.2f deg  alpha %+8.2f deg  wheel %5d rpm  faults 0x%04X  lost %d" % (
        sample.state, units.tilt_deg(sample.phi), units.gimbal_deg(sample.alpha, cpr),
        sample.wheel_rpm, sample.faults, lost))


def status_dict(sample, cpr, lost):
    d = dataclasses.asdict(sample)
    d.update(phi_deg=units.tilt_deg(sample.phi), alpha_deg=units.gimbal_deg(sample.alpha, cpr),
             lost=lost)
    return d


def run_status(args):
    if args.duration is not None and args.duration <= 0:
        raise UsageError("--duration must be positive")
    live = sys.stdout.isatty() and not wants_json(args)
    with open_cart(args) as cart:
        cpr = units.gimbal_counts_per_rev(cart.get(["gimbal_cpr", "gimbal_gear"])
                                          if _has(cart, "gimbal_cpr", "gimbal_gear") else {})
        with cart.stream(STATUS_RATE_HZ) as s:
            last_print = 0.0
            for sample in s.samples(duration=args.duration, count=1 if args.once else None):
                now = time.monotonic()
                if live:
                    sys.stdout.write("\r" + status_line(sample, cpr, s.lost))
                    sys.stdout.flush()
                elif args.once or now - last_print >= 0.5:
                    if wants_json(args):
                        print(json.dumps(status_dict(sample, cpr, s.lost)), flush=True)
                    else:
                        print(status_line(sample, cpr, s.lost), flush=True)
                    last_print = now
        if live:
            sys.stdout.write("\n")
    return 0


def _has(cart, *names):
    return all(n in cart.params().by_name for n in names)

