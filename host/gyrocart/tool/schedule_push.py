"""The gain schedule on the cart: `gyrocart design --schedule` and the schedule part of
`gyrocart params`.

The firmware's table (firmware/logic/param_table.h, docs/control.md): point 0 is
(wheel_arm, k_alpha, c_alpha, k_phi, k_phidot), points 1..3 are (schedN_rpm,
schedN_k_alpha, ...), sched_n of them are used, speeds strictly increasing by >= 256
rpm; wheel_sag is how far below wheel_arm the flywheel may sag while balancing (on
point 0's gains, warning WHEEL_LOW) before the WHEEL_SLOW fault.

design --schedule: the model designs the schedule (gyrocart.model.schedule) and checks
it densely; the gains are converted with the one SI <-> firmware conversion
(model_link.scales_for via gain_scales), rounded to what the firmware holds, and the
dense check is run AGAIN on the held values; only a schedule that passes as held is
pushed, in ONE PARAM_SET (all points, sched_n, wheel_arm, wheel_sag change at one tick
or not at all), then read back.
"""

import math

from ..errors import UsageError
from ..optvalues import finite, positive, rpm
from ..protocol.schedule_table import GAIN_SUFFIX, MAX_POINTS, point_names
from . import model_link
from .common import emit_json, encoders, open_cart, progress, push_verified, table, wants_json, warn

SI_NAMES = model_link.SI_NAMES


def has_schedule(tbl):
    return "sched_n" in tbl.by_name and all(n in tbl.by_name for n in point_names(MAX_POINTS - 1)[1])


def read_table(cart, tbl):
    """[(rpm, (k_alpha, c_alpha, k_phi, k_phidot) in firmware units)] of the used points,
    and the wheel_sag in force."""
    names = ["sched_n", "wheel_sag"]
    for i in range(MAX_POINTS):
        s, g = point_names(i)
        names += [s] + g
    vals = cart.get(names)
    n = int(vals["sched_n"])
    pts = []
    for i in range(min(n, MAX_POINTS)):
        s, g = point_names(i)
        pts.append((int(vals[s]), tuple(float(vals[x]) for x in g)))
    return pts, int(vals["wheel_sag"])


def schedule_rows(pts, scales=None):
    rows = []
    for i, (rpm, fw) in enumerate(pts):
        row = [i, rpm] + ["%.6g" % v for v in fw]
        if scales is not None:
            row += ["%.5g" % v for v in scales.to_si(*fw)]
        rows.append(row)
    return rows


def print_schedule(pts, sag, scales=None):
    """The table as `params` shows it after the parameter list."""
    print()
    print("gain schedule: %d point%s; arming speed (point 0) %d rpm; faults below %d rpm "
          "(wheel_sag %d)" % (len(pts), "" if len(pts) == 1 else "s", pts[0][0], max(0, pts[0][0] - sag), sag))
    head = ["point", "rpm", "k_alpha", "c_alpha", "k_phi", "k_phidot"]
    if scales is not None:
        head += ["K_alpha N m/rad", "C_alpha N m s/rad", "K_phi N m/rad", "K_phidot N m s/rad"]
    print(table(schedule_rows(pts, scales), head))
    if scales is None:
        print("(firmware units; give --cart FILE for the SI gains)")


def schedule_json(pts, sag, scales=None):
    out = {"points": [], "wheel_sag": sag, "arming_rpm": pts[0][0]}
    for rpm, fw in pts:
        d = {"rpm": rpm, "firmware": dict(zip(GAIN_SUFFIX, fw))}
        if scales is not None:
            d["si"] = dict(zip(SI_NAMES, scales.to_si(*fw)))
        out["points"].append(d)
    return out


def register_options(p):
    """design's --schedule options."""
    g = p.add_argument_group("gain schedule (--schedule)")
    g.add_argument("--schedule", action="store_true",
                   help="design gains at flywheel speeds from --min-rpm to --max-rpm (LQR), checked "
                        "densely as the firmware interpolates them; push the whole table")
    g.add_argument("--min-rpm", type=rpm, default=2000.0, help="arming speed = lowest point (default 2000)")
    g.add_argument("--max-rpm", type=rpm, help="top point (default: the cart file's speed)")
    g.add_argument("--zeta", type=finite, default=0.25, help="least damping ratio required (default 0.25)")
    g.add_argument("--decay", type=finite, default=0.5, help="real parts <= -DECAY 1/s (default 0.5)")
    g.add_argument("--points", type=int, default=2, help="points to start from (default 2)")
    g.add_argument("--max-points", type=int, default=MAX_POINTS, help="at most (default and limit 4)")
    g.add_argument("--step-rpm", type=positive, default=5.0, help="dense check spacing (default 5 rpm)")
    g.add_argument("--wheel-sag", type=int,
                   help="rpm below the arming speed the cart may keep balancing (default: half the way "
                        "to where point 0's gains turn unstable, in whole 10 rpm)")


def _finite_positive(name, v):
    if v is None or not math.isfinite(v) or v <= 0:
        raise UsageError("--%s must be a positive number" % name)


def run_schedule(args, maxima, psidot):
    for name in ("min_rpm", "zeta", "decay", "step_rpm"):
        _finite_positive(name.replace("_", "-"), getattr(args, name))
    if not 1 <= args.max_points <= MAX_POINTS:
        raise UsageError("--max-points must be 1..%d (the firmware's table)" % MAX_POINTS)
    if args.gains or args.method != "lqr" or args.phidot_gain:
        raise UsageError("--schedule designs by LQR with three gains: no --gains, --method place or "
                         "--phidot-gain")
    model = model_link.load()
    from ..model import schedule as S
    from ..model.gains import Gains
    cartm = model.cart.load_cart(args.cart)
    hi = args.max_rpm if args.max_rpm is not None else cartm.Omega * 30 / math.pi
    _finite_positive("max-rpm", hi)
    res = S.design_schedule(cartm, args.min_rpm, hi, args.zeta, args.decay, args.max_points, args.points,
                            maxima, args.step_rpm, psidot)
    if not res["ok"]:
        c = res["check"]
        raise model_link.UnstableGains(
            "no schedule of at most %d points meets damping >= %g and decay >= %g over %g..%g rpm "
            "(fails at %s): not pushed" % (args.max_points, args.zeta, args.decay, args.min_rpm, hi,
                                           ", ".join("%g..%g rpm" % tuple(f) for f in c["failing"])))
    pts_si = res["points"]
    with open_cart(args) as cart:
        tbl = cart.params()
        if not has_schedule(tbl):
            raise UsageError("this firmware has no gain schedule (no sched_n parameter): update it")
        scales, warnings = model_link.gain_scales(model, cartm, encoders(cart), cart.identity().control_hz)
        for w in warnings:
            warn(w)
        values = {"sched_n": len(pts_si)}
        held = []
        for i, (rpm, G) in enumerate(pts_si):
            s, gnames = point_names(i)
            fw = scales.to_firmware(G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot)
            values[s] = int(round(rpm))
            values.update({n: fw[suf] for n, suf in zip(gnames, GAIN_SUFFIX)})
        # the held values: rounded to 2^-Q, range-checked by the firmware's own descriptions
        assigns = tbl.raw_assignments(values)
        raw = {p.name: r for p, r in assigns}
        for i in range(len(pts_si)):
            s, gnames = point_names(i)
            fw_held = [tbl.by_name[n].scaled(raw[n]) for n in gnames]
            held.append((raw[s], Gains(*scales.to_si(*fw_held))))
        chk = S.check_schedule(cartm, held, args.min_rpm, hi, args.zeta, args.decay, args.step_rpm, psidot)
        floor = S.hold_floor(cartm, held, psidot)
        # the firmware's smallest sag (its hysteresis between arming and the fault) from its
        # own description of wheel_sag
        sag_min = tbl.by_name["wheel_sag"].min
        if args.wheel_sag is None:
            sag = sag_min if floor is None else max(sag_min, int((held[0][0] - floor) / 2 // 10 * 10))
        else:
            sag = args.wheel_sag
        if floor is not None and held[0][0] - sag <= floor:
            raise UsageError("wheel_sag %d would let the cart balance down to %d rpm, where point 0's "
                             "gains are unstable (below %.0f rpm): not pushed" % (sag, held[0][0] - sag, floor))
        values["wheel_sag"] = sag
        # the speed loop's set point from the cart file too (model.wheelspeeds: its one source),
        # and point 0, the arming speed, far enough below it to arm
        values["wheel_rpm"] = model.wheelspeeds.rpm_of(cartm)
        bad = model.wheelspeeds.disagreement(cartm.Omega * 30 / math.pi, values["wheel_rpm"], held[0][0], sag_min)
        if bad:
            raise UsageError("%s: not pushed" % bad[1])
        assigns = tbl.raw_assignments(values)
        result = {"points": [dict(rpm=r, si=G.as_dict(), firmware=values_of(tbl, raw, i))
                             for i, (r, G) in enumerate(held)],
                  "wheel_sag": sag, "hold_stable_down_to_rpm": floor,
                  "check": {k: chk[k] for k in ("ok", "speeds_checked", "min_damping", "min_damping_rpm",
                                                "max_real", "max_real_rpm", "failing")},
                  "rpm_lo": args.min_rpm, "rpm_hi": hi, "zeta": args.zeta, "decay": args.decay,
                  "raw": {p.name: r for p, r in assigns}, "pushed": False, "saved": False}
        if not chk["ok"]:
            _report(args, result)
            raise model_link.UnstableGains("the schedule as the firmware would hold it fails the dense check: "
                                           "not pushed")
        if args.push:
            progress("pushing the gain schedule (%d parameters, one set)" % len(assigns))
            push_verified(cart, assigns, "schedule", result, args.save)
    _report(args, result)
    return 0


def values_of(tbl, raw, i):
    """Point i's held gains in firmware units, keyed k_alpha .. k_phidot (as params shows)."""
    _, gnames = point_names(i)
    return {suf: tbl.by_name[n].scaled(raw[n]) for n, suf in zip(gnames, GAIN_SUFFIX)}


def _report(args, result):
    if wants_json(args):
        emit_json(result)
        return
    rows = []
    for i, p in enumerate(result["points"]):
        fw = list(p["firmware"].values())
        rows.append([i, p["rpm"]] + ["%.5g" % p["si"][n] for n in SI_NAMES] + ["%.6g" % v for v in fw])
    print(table(rows, ["point", "rpm"] + list(SI_NAMES) + list(GAIN_SUFFIX)))
    c = result["check"]
    print("as held, interpolated: %s over %g..%g rpm (%d speeds): least damping %.3f at %g rpm, "
          "largest real part %.3g 1/s at %g rpm" % (
              "PASSES" if c["ok"] else "FAILS", result["rpm_lo"], result["rpm_hi"], c["speeds_checked"],
              c["min_damping"], c["min_damping_rpm"], c["max_real"], c["max_real_rpm"]))
    fl = result["hold_stable_down_to_rpm"]
    print("arming speed %d rpm; wheel_sag %d: balancing continues down to %d rpm (point 0's gains stable "
          "down to %s)" % (result["points"][0]["rpm"], result["wheel_sag"],
                           result["points"][0]["rpm"] - result["wheel_sag"],
                           "?" if fl is None else "%.0f rpm" % fl))
    if result["pushed"]:
        print("pushed in one set and read back%s" % (", saved to EEPROM" if result["saved"] else " (not saved)"))
