"""`gyrocart design --cart FILE --gains ... [--push] [--save]`: SI gains of the
paper's law -> firmware units, checked as the firmware will hold them
(quantized), then pushed atomically and read back."""

from ..device.errors import VerifyFailed
from ..device.params import format_value
from ..errors import UsageError
from . import model_link
from .common import device_options, emit_json, open_cart, progress, table, wants_json, warn

SI_NAMES = ("K_alpha", "C_alpha", "K_phi", "K_phidot")
FW_NAMES = ("k_alpha", "c_alpha", "k_phi", "k_phidot")


def register(sub):
    p = sub.add_parser("design", parents=[device_options()],
                       help="convert SI gains to firmware units, check stability, push them")
    p.add_argument("--cart", required=True, metavar="FILE", help="cart file (TOML) of the model")
    p.add_argument("--gains", required=True, metavar="K_alpha=..,C_alpha=..,K_phi=..[,K_phidot=..]",
                   help="the paper's gains in SI units (N m/rad, N m s/rad)")
    p.add_argument("--psidot", type=float, default=0.0, help="turn rate for the stability test (rad/s)")
    p.add_argument("--push", action="store_true", help="set the gains on the cart and read them back")
    p.add_argument("--save", action="store_true", help="with --push: save them to the EEPROM")
    p.set_defaults(func=run)


def parse_gains(text):
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in SI_NAMES:
            raise UsageError("--gains: expected %s=VALUE, got %r" % ("|".join(SI_NAMES), item))
        try:
            out[name] = float(value)
        except ValueError:
            raise UsageError("--gains: %s=%r is not a number" % (name, value)) from None
    missing = [n for n in SI_NAMES[:3] if n not in out]
    if missing:
        raise UsageError("--gains: missing %s" % ", ".join(missing))
    return tuple(out.get(n, 0.0) for n in SI_NAMES)


def run(args):
    if args.save and not args.push:
        raise UsageError("--save needs --push")
    si = parse_gains(args.gains)
    model = model_link.load()
    cartm = model.cart.load_cart(args.cart)
    with open_cart(args) as cart:
        tbl = cart.params()
        fw_params = cart.get([n for n in ("gimbal_cpr", "gimbal_gear") if n in tbl.by_name])
        scales, warnings = model_link.gain_scales(model, cartm, fw_params,
                                                  cart.identity().control_hz)
        for w in warnings:
            warn(w)
        fw = scales.to_firmware(*si)
        assigns = tbl.raw_assignments({n: fw[n] for n in FW_NAMES})
        held = [p.scaled(raw) for p, raw in assigns]
        si_held = scales.to_si(*held)
        stable, poles = model_link.stability(model, cartm, si_held, args.psidot)
        rows = [(sn, "%.6g" % a, p.name, format_value(p, raw), raw, "%.6g" % b,
                 "%.2g" % (abs(b - a) / abs(a) if a else abs(b)))
                for sn, a, (p, raw), b in zip(SI_NAMES, si, assigns, si_held)]
        result = {"si": dict(zip(SI_NAMES, si)), "firmware": {p.name: p.scaled(r) for p, r in assigns},
                  "raw": {p.name: r for p, r in assigns}, "si_held": dict(zip(SI_NAMES, si_held)),
                  "stable": stable, "poles": [[z.real, z.imag] for z in poles],
                  "torque_per_duty": scales.torque_per_duty, "motor_damping": scales.motor_damping,
                  "pushed": False, "saved": False}
        if not stable:
            _report(args, rows, result)
            raise model_link.UnstableGains(
                "the gains as the firmware holds them are unstable for this cart: not pushed")
        if args.push:
            progress("pushing gains")
            cart.set_raw(assigns)
            back = cart.get_raw([p for p, _ in assigns])
            if back != [raw for _, raw in assigns]:
                raise VerifyFailed("read-back differs from the gains pushed: %s" % back)
            result["pushed"] = True
            if args.save:
                cart.save()
                result["saved"] = True
    _report(args, rows, result)
    return 0


def _report(args, rows, result):
    if wants_json(args):
        emit_json(result)
        return
    print(table(rows, ("gain", "SI asked", "param", "firmware", "raw", "SI held", "rel. err")))
    print("closed loop %s; poles %s" % (
        "STABLE" if result["stable"] else "UNSTABLE",
        ", ".join("%.3g%+.3gj" % tuple(p) for p in result["poles"])))
    if result["pushed"]:
        print("pushed and read back%s" % (", saved to EEPROM" if result["saved"] else
                                          " (not saved)"))
