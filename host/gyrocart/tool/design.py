"""`gyrocart design --cart FILE [--method lqr|place ... | --gains ...] [--push] [--save]`.

Gains of the paper's law designed by the model (LQR or pole placement,
gyrocart.model.design), or given in SI units; converted to firmware units
through the motor, H-bridge and encoder models (device.units.GainScales, the
same conversion the HIL scenarios use), rounded to what the firmware can hold
(its Q formats and ranges, from its own parameter descriptions), and checked
AS HELD with the exact stability test, and then on the nonlinear plant with the gimbal's
friction and quantized sensors (model.designcheck, with the friction compensation designed
with the gains or given by the compensation options): a set that does not come to rest
(CYCLES, FALLS) exits with status 5.  The flywheel's firmware speeds (wheel_rpm, wheel_arm,
wheel_sag) follow from the cart file (model.wheelspeeds).  --schedule designs, checks and
pushes a gain schedule on flywheel speed instead (tool/schedule_push.py).  Unstable,
cycling or out-of-range sets are never sent; --push sets the gains and the speeds that
differ from the cart's in one atomic PARAM_SET and reads them back.
"""

import argparse
import math

from .. import exits
from ..device.params import format_value
from ..errors import GyrocartError, UsageError
from ..helptext import command
from ..optvalues import finite, positive
from . import model_link, schedule_push
from .common import (device_options, emit_json, encoders, open_cart, progress, push_verified, table,
                     wants_json, warn)

SI_NAMES = model_link.SI_NAMES
FW_NAMES = ("k_alpha", "c_alpha", "k_phi", "k_phidot")
SPEED_NAMES = ("wheel_rpm", "wheel_arm", "wheel_sag")


class DoesNotComeToRest(GyrocartError):
    """The set, as the firmware would hold it, cycles or falls on the nonlinear plant."""

    exit_status = exits.CHECK_FAILED


def register(sub):
    p = command(sub, "design", "design gains with the model (or convert given SI gains), check "
                "them as the firmware holds them, push",
                "Gains of the paper's law from the model (LQR or pole placement) or given in SI "
                "units, converted to firmware units through the motor, bridge and encoder "
                "models, rounded as the firmware holds them and checked again with the exact "
                "stability test; --push sets them in one atomic set and reads them back. "
                "--schedule does the same for a gain schedule on flywheel speed.",
                ["gyrocart design --cart host/gyrocart/data/scaled-cart.toml --push",
                 "gyrocart design --cart cart.toml --method place --poles -20+25j,-20-25j,-15,-1",
                 "gyrocart design --cart cart.toml --schedule --push --save"],
                parents=[device_options()])
    p.add_argument("--cart", required=True, metavar="FILE", help="cart file (TOML) of the model")
    p.add_argument("--method", choices=("lqr", "place"), default="lqr",
                   help="how the model designs the gains (default lqr); ignored with --gains")
    p.add_argument("--gains", metavar="K_alpha=..,C_alpha=..,K_phi=..[,K_phidot=..]",
                   help="use these SI gains (N m/rad, N m s/rad) instead of designing")
    p.add_argument("--poles", metavar="P1,P2,P3,P4", help="--method place: four poles, e.g. "
                   "'-20+25j,-20-25j,-15,-1'")
    p.add_argument("--phidot-gain", action="store_true", help="design with the phidot gain too")
    try:
        from ..model.comp_args import add_compensation_options
        from ..model.design import DEFAULT_MAX
    except ImportError:           # no model: `design` stops with ModelUnavailable when run
        DEFAULT_MAX, add_compensation_options = {}, None
    # not given: the model's defaults (design.DEFAULT_MAX; --schedule: schedule.SCHEDULE_MAX)
    for name, unit in (("phi", "deg"), ("alpha", "deg"), ("phidot", "deg/s")):
        dflt = "%g" % math.degrees(DEFAULT_MAX[name]) if name in DEFAULT_MAX else "the model's"
        if name == "alpha":
            dflt += ", 30 with --schedule"
        p.add_argument("--max-%s" % name, type=positive, metavar=unit.upper(),
                       help="lqr: largest acceptable %s, %s (default %s)" % (name, unit, dflt))
    for name, key, unit, meta in (("alphadot", "alphadot", "rad/s", "RAD/S"), ("torque", "M_u", "N m", "NM")):
        dflt = DEFAULT_MAX.get(key)
        p.add_argument("--max-%s" % name, type=positive, metavar=meta,
                       help="lqr: largest %s, %s (default %s)" % (
                           "gimbal torque M_u" if name == "torque" else name, unit,
                           "%g" % dflt if dflt else "the model's"))
    if add_compensation_options is not None:
        add_compensation_options(p)
    p.add_argument("--psidot", type=finite, help="turn rate for design and test, rad/s "
                   "(default: the cart file's track)")
    p.add_argument("--push", action="store_true", help="set the gains on the cart and read them back")
    p.add_argument("--save", action="store_true", help="with --push: save them to the EEPROM")
    schedule_push.register_options(p)
    p.set_defaults(func=run)


def parse_gains(text):
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in SI_NAMES:
            raise UsageError("--gains: expected %s=VALUE, got %r" % ("|".join(SI_NAMES), item))
        if name in out:
            raise UsageError("--gains: %s given twice" % name)
        try:
            out[name] = finite(value)
        except argparse.ArgumentTypeError as exc:
            raise UsageError("--gains: %s: %s" % (name, exc)) from None
    missing = [n for n in SI_NAMES[:3] if n not in out]
    if missing:
        raise UsageError("--gains: missing %s" % ", ".join(missing))
    return tuple(out.get(n, 0.0) for n in SI_NAMES)


def parse_poles(text):
    if not text:
        raise UsageError("--method place needs --poles P1,P2,P3,P4")
    try:
        return [complex(p.strip().replace(" ", "")) for p in text.split(",")]
    except ValueError:
        raise UsageError("--poles: cannot read %r (example: -20+25j,-20-25j,-15,-1)" % text) from None


def lqr_maxima(args):
    """The LQR maxima given, in SI; None for those not given (the model's defaults)."""
    def rad(v):
        return None if v is None else math.radians(v)
    return dict(phi=rad(args.max_phi), alpha=rad(args.max_alpha), phidot=rad(args.max_phidot),
                alphadot=args.max_alphadot, M_u=args.max_torque)


def si_gains(args, model, cartm, psidot, alpha_deg=None):
    """(SI gains, how they were obtained, the designer's result or None) - asked for,
    or designed by the model (alpha_deg: this LQR alpha weight instead of --max-alpha)."""
    if args.gains:
        return parse_gains(args.gains), "given", None
    maxima = lqr_maxima(args)
    if alpha_deg is not None:
        maxima["alpha"] = math.radians(alpha_deg)
    poles = parse_poles(args.poles) if args.method == "place" else None
    si, res = model_link.design(model, cartm, args.method, maxima, poles, args.phidot_gain, psidot)
    return si, res["method"], res


def run(args):
    if args.save and not args.push:
        raise UsageError("--save needs --push")
    if args.gains and (args.poles or args.phidot_gain):
        raise UsageError("--gains gives the gains: --poles and --phidot-gain are for designing")
    if args.schedule:
        model = model_link.load()
        cartm = model.cart.load_cart(args.cart)
        psidot = cartm.psidot if args.psidot is None else args.psidot
        maxima = lqr_maxima(args)
        return schedule_push.run_schedule(args, maxima, psidot)
    model = model_link.load()
    cartm = model.cart.load_cart(args.cart)
    psidot = cartm.psidot if args.psidot is None else args.psidot
    # LQR without --max-alpha: the alpha weight is stepped down while the designed set does worse
    # than the firmware's defaults (model.designcheck.design_on_rungs); otherwise one set
    laddered = not args.gains and args.method == "lqr" and args.max_alpha is None
    given = not args.gains and args.method == "lqr" and args.max_alpha is not None
    rungs = list(model.designcheck.ALPHA_RUNGS_DEG) if laddered else [args.max_alpha] if given else [None]
    # before connecting: nothing to undo; a weight without a design is left out of the ladder
    sets = model.designcheck.designable(rungs, lambda a: si_gains(args, model, cartm, psidot, a))
    rungs = list(sets)
    with open_cart(args) as cart:
        tbl = cart.params()
        scales, warnings = model_link.gain_scales(model, cartm, encoders(cart),
                                                  cart.identity().control_hz)
        for w in warnings:
            warn(w)
        held_sets = {}

        def hold(rung):
            """The rung's gains as the firmware would hold them, and the exact test."""
            si, how, designed = sets[rung]
            fw = scales.to_firmware(*si)
            # rounded to 2^-Q and range-checked by the firmware's own descriptions
            # (ParameterError, status 18, before anything is sent)
            assigns = tbl.raw_assignments({n: fw[n] for n in FW_NAMES})
            si_held = scales.to_si(*[p.scaled(raw) for p, raw in assigns])
            held_sets[rung] = (si, how, designed, assigns, si_held,
                               model_link.stability(model, cartm, si_held, psidot))
            return held_sets[rung]

        for rung in rungs:
            stable = hold(rung)[5][0]
            if not stable:
                break
        if stable:
            # the firmware's defaults as it runs them on this cart: its default gains through the scales
            dflt = scales.to_si(*[tbl.by_name[n].scaled(tbl.by_name[n].default) for n in FW_NAMES])
            defaults = (model.gains.Gains(*dflt), model.compensation.FIRMWARE_DEFAULT)
            rung, checked = model.designcheck.design_on_rungs(
                cartm, lambda a: model.gains.Gains(*held_sets[a][4]), rungs,
                model.comp_args.compensation_from(args), psidot, _rate_cutoff(model, cart, tbl), progress, defaults)
        si, how, designed, assigns, si_held, (stable, poles, window) = held_sets[rung]
        placement = model.design.placement_lines(designed) if designed else []
        rows = [(sn, "%.6g" % a, p.name, format_value(p, raw), raw, "%.6g" % b,
                 "%.2g" % (abs(b - a) / abs(a) if a else abs(b)))
                for sn, a, (p, raw), b in zip(SI_NAMES, si, assigns, si_held)]
        result = {"method": how, "psidot": psidot,
                  "si": dict(zip(SI_NAMES, si)), "firmware": {p.name: p.scaled(r) for p, r in assigns},
                  "raw": {p.name: r for p, r in assigns}, "si_held": dict(zip(SI_NAMES, si_held)),
                  "stable": stable, "poles": [[z.real, z.imag] for z in poles],
                  "kphi_window": [_num(window[0]), _num(window[1])],
                  "torque_per_duty": scales.torque_per_duty, "motor_damping": scales.motor_damping,
                  "rad_per_tilt_count": scales.rad_per_tilt_count,
                  "rad_per_gimbal_count": scales.rad_per_gimbal_count,
                  "pushed": False, "saved": False}
        if rung is not None:
            result["max_alpha_deg"] = rung
        if designed and "requested_poles" in designed:
            result.update({k: designed[k] for k in ("requested_poles", "placement_error", "placed")})
        if not stable:
            _report(args, rows, result, placement)
            raise model_link.UnstableGains(
                "the gains as the firmware would hold them are unstable for this cart: not pushed")
        G_held = model.gains.Gains(*si_held)
        result.update(checked)
        comp = model.compensation.Compensation(**result["compensation"])
        speeds = model.wheelspeeds.flywheel_params(cartm, G_held, psidot, tbl.by_name["wheel_sag"].min)
        now = {n: int(v) for n, v in cart.get(list(SPEED_NAMES)).items()}
        changes = {n: speeds[n] for n in SPEED_NAMES if now[n] != speeds[n]}
        result["flywheel"] = dict(speeds, firmware_before=now, changed=sorted(changes))
        # range-checked by the firmware's own descriptions before anything is sent
        assigns += tbl.raw_assignments(changes) if changes else []
        result["raw"] = {p.name: r for p, r in assigns}
        comp_assigns = _compensation_assigns(tbl, scales, comp)
        result["compensation_in_firmware"] = comp_assigns is not None
        if not result["check"]["at_rest"]:
            _report(args, rows, result, placement)
            raise DoesNotComeToRest("the set does not come to rest on the nonlinear plant (%s)%s" % (
                result["check"]["verdict"], ": not pushed" if args.push else ""))
        if comp_assigns is None and comp.enabled:
            lack = ("this firmware lacks the friction compensation parameters of the designed compensation, "
                    "and the set is at rest only with it")
            if args.push:
                _report(args, rows, result, placement)
                raise DoesNotComeToRest(lack + ": not pushed")
            warn(lack + ": --push would refuse it")
        assigns += comp_assigns or []
        result["raw"] = {p.name: r for p, r in assigns}
        result["with_gains"] = {p.name: p.scaled(r) for p, r in assigns if p.name not in FW_NAMES}
        if args.push:
            progress("pushing gains%s%s" % (", flywheel speeds" if changes else "",
                                            ", compensation" if comp_assigns else ""))
            # the gains, the speeds that change and the compensation at one tick, or none
            push_verified(cart, assigns, "design", result, args.save)
    _report(args, rows, result, placement)
    return 0


def _rate_cutoff(model, cart, tbl):
    """The rate filter's corner the firmware runs (Hz): the check uses the same."""
    if "rate_cutoff" in tbl.by_name:
        return float(cart.get(["rate_cutoff"])["rate_cutoff"])
    return model.designcheck.RATE_CUTOFF_HZ


def _compensation_assigns(tbl, scales, comp):
    """[(Param, raw)] of the compensation in the firmware's units (the gains' scales, rounded
    and range-checked by the firmware's own descriptions), or None when the firmware lacks a
    parameter the compensation needs.  The whole compensation, as one set: the parts not used
    are zeroed (dither 0, obs_hz 0, no feedforward), the observer's model (obs_k5, obs_cm,
    obs_h) is the cart file's.  A firmware without the observer's parameters gets the others
    alone when the observer is off."""
    fw = scales.compensation_to_firmware(comp.coulomb, comp.width, comp.viscous, comp.dither,
                                         comp.dither_ticks, comp.observer_hz, comp.observer_max)
    if not all(n in tbl.by_name for n in fw):
        if comp.observer_hz:
            return None
        fw = {n: v for n, v in fw.items() if not n.startswith("obs_")}
        if not all(n in tbl.by_name for n in fw):
            return None
    return tbl.raw_assignments(fw)


def _num(x):
    return None if x is None or not math.isfinite(x) else float(x)


def _report(args, rows, result, placement=()):
    if wants_json(args):
        emit_json(result)
        return
    print("gains: %s; torque %.4g N m per duty step, C_m %.4g N m s/rad" % (
        result["method"], result["torque_per_duty"], result["motor_damping"]))
    for line in placement:
        print(line)
    print(table(rows, ("gain", "SI asked", "param", "firmware", "raw", "SI held", "rel. err")))
    chk = result.get("check")
    word = ("UNSTABLE" if not result["stable"] else "STABLE" if chk is None or chk["at_rest"] else
            "NOT AT REST (linearly stable only)")
    print("as held: closed loop %s; poles %s" % (
        word, ", ".join("%.3g%+.3gj" % tuple(p) for p in result["poles"])))
    if chk is not None:
        print("on the nonlinear plant (friction, quantized sensors, %g Hz rate filter; from phi %g deg, "
              "alpha %g deg, %g s): %s" % (chk["rate_cutoff_hz"], chk["phi0_deg"], chk["alpha0_deg"],
                                          chk["duration_s"], chk["verdict"]))
        from ..model.designcheck import comparison_lines, compensation_lines
        for line in compensation_lines(result) + comparison_lines(result):
            print(line)
    f = result.get("flywheel")
    if f is not None:
        print("flywheel from the cart file: wheel_rpm %d, wheel_arm %d, wheel_sag %d (gains stable down to "
              "%.0f rpm)%s" % (f["wheel_rpm"], f["wheel_arm"], f["wheel_sag"], f["stable_down_to_rpm"],
                              "; the cart holds %s" % ", ".join("%s %d" % (n, f["firmware_before"][n])
                                                               for n in f["changed"]) if f["changed"] else ""))
    lo, hi = result["kphi_window"]
    if lo is not None:
        print("stable K_phi for these K_alpha, C_alpha: %.4g .. %.4g N m/rad (held %.4g)" % (
            lo, hi, result["si_held"]["K_phi"]))
    extra = result.get("with_gains")
    if extra:
        print("with the gains (firmware units): %s" % ", ".join("%s = %s" % kv for kv in extra.items()))
    if result["pushed"]:
        print("pushed and read back%s" % (", saved to EEPROM" if result["saved"] else
                                          " (not saved)"))
