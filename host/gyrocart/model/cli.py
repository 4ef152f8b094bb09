"""`gyrocart model ...`: analyze, design, simulate, figures.  Every subcommand takes --json."""

import argparse
import csv
import json
import math
import os
import shlex

from .. import exits
from ..errors import OutputFileError, UsageError
from ..helptext import command
from ..optvalues import finite, positive, rpm
from ..outpaths import output_dir, output_file
from .cart import SCALED_CART, load_cart
from .comp_args import add_compensation_options, compensation_from
from .gains import Gains

# Samples of one `simulate` run (the default 5 s at 1 ms: 5000); every sample is kept
# in memory, a few hundred bytes each with --plant.
MAX_SAMPLES = 2000000


def register(subparsers):
    p = command(subparsers, "model", "plant model: stability analysis, gain design, simulation, figures",
                "The paper's plant model of the gyro cart, for a cart file (default: the "
                "shipped scaled cart). Every subcommand takes --json.",
                ["gyrocart model analyze --K-alpha -0.1434 --C-alpha 0.0558 --K-phi 3.18",
                 "gyrocart model design --help"])
    sub = p.add_subparsers(dest="model_command", metavar="SUBCOMMAND")
    p.set_defaults(func=lambda a: p.error("no subcommand given (`gyrocart model --help` lists them)"))

    def common(sp, gains=True, gains_required=True):
        sp.add_argument("--cart", default=SCALED_CART, help="cart TOML file (default: the shipped scaled cart)")
        sp.add_argument("--json", action="store_true", default=argparse.SUPPRESS,
                        help="machine-readable output")
        if gains:
            sp.add_argument("--K-alpha", type=finite, required=gains_required, help="N m/rad (stable needs < 0)")
            sp.add_argument("--C-alpha", type=finite, required=gains_required, help="N m s/rad")
            sp.add_argument("--K-phi", type=finite, required=gains_required, help="N m/rad")
            sp.add_argument("--K-phidot", type=finite, default=0.0, help="N m s/rad (not in the paper; default 0)")

    a = command(sub, "analyze", "paper's conditions, exact test, poles, margins, K_phi window",
                "A gain set against the linearized cart: the paper's stability conditions "
                "(necessary only), the exact Routh-Hurwitz test, the poles, damping and decay, "
                "the stable K_phi window, gain margins and the critical turn rate.\n\n"
                "Then the loop through the actuator (sensors, rate filter, the 1 ms tick and the "
                "compensation given, the disturbance observer with --observer-hz): its poles, "
                "margins and the flywheel speed it stays stable down to; and the gimbal "
                "friction's limit cycle by describing function on that loop (docs/model.md).",
                ["gyrocart model analyze --K-alpha -0.1434 --C-alpha 0.0558 --K-phi 3.18",
                 "gyrocart model analyze --cart my-cart.toml --K-alpha -0.1 --C-alpha 0.05 "
                 "--K-phi 3 --psidot -0.5 --json",
                 "gyrocart model analyze --K-alpha -0.31145 --C-alpha 0.048773 --K-phi 2.90987 "
                 "--observer-hz 160"])
    common(a)
    a.add_argument("--psidot", type=finite, help="turn rate, rad/s (default: from the cart's track)")
    a.add_argument("--order", type=int, choices=(1, 2), default=1,
                   help="1: eq (27) corrected; 2: plus the psidot^2 terms")
    a.add_argument("--rate-cutoff", type=positive, default=40.0, metavar="HZ",
                   help="the firmware's rate filter in the friction analysis, Hz (default 40)")
    add_compensation_options(a)
    a.set_defaults(func=cmd_analyze)

    fs = command(sub, "friction-study", "compare the gimbal friction compensations on uncertain friction",
                 "Feedforward, dither, a disturbance observer and an integrator, each tuned on the "
                 "nominal cart, run on 0.5x to 2x its gimbal friction and the sharp law (model, "
                 "quantized sensors, 40 Hz rate filter); the table of docs/friction.md.",
                 ["gyrocart model friction-study", "gyrocart model friction-study --quick --json"])
    common(fs, gains=False)
    fs.add_argument("--quick", action="store_true", help="only the 0.5x, 2x, sharp 2x and 4000 rpm plants")
    fs.set_defaults(func=cmd_friction_study)

    d = command(sub, "design", "gains and friction compensation, checked by the exact test and on "
                "the nonlinear plant",
                "LQR with Bryson weights from the largest acceptable deviations (--max-...), or "
                "pole placement (--method place --poles): the paper's three gains, or four "
                "with --phidot-gain; the result is checked by the exact test.  The gimbal "
                "friction's dither is designed with the gains (or given by the compensation "
                "options), and both are checked on the nonlinear plant with friction and "
                "quantized sensors from phi0 2 deg, alpha0 25 deg: at rest, CYCLES or FALLS. "
                "Exit status 5 when the set does not come to rest.",
                ["gyrocart model design --max-phi 1 --max-torque 0.3",
                 "gyrocart model design --method place --poles -60,-8,-6+3j,-6-3j"])
    common(d, gains=False)
    d.add_argument("--method", choices=("lqr", "place"), default="lqr")
    d.add_argument("--poles", help="four poles for --method place, e.g. '-60,-8,-6+3j,-6-3j'")
    d.add_argument("--phidot-gain", action="store_true", help="also use a phidot gain (4 gains)")
    d.add_argument("--psidot", type=finite, default=0.0, help="design turn rate, rad/s")
    try:
        from .design import DEFAULT_MAX
    except ImportError:       # a model without its designer: `model design` fails when run
        DEFAULT_MAX = dict(phi=0.0, alpha=0.0, phidot=0.0, alphadot=0.0, M_u=0.0)
    for name, unit, dflt in (("phi", "deg", math.degrees(DEFAULT_MAX["phi"])),
                             ("phidot", "deg/s", math.degrees(DEFAULT_MAX["phidot"]))):
        d.add_argument("--max-%s" % name, type=positive, default=dflt, help="LQR: largest %s, %s (default %g)" % (name, unit, dflt))
    d.add_argument("--max-alpha", type=positive, default=None, metavar="DEG",
                   help="LQR: largest alpha, deg, used as given (default: %s, stepped down while the designed "
                        "set does worse than the firmware's defaults)" % ", ".join("%g" % a for a in _alpha_rungs()))
    d.add_argument("--max-alphadot", type=positive, default=DEFAULT_MAX["alphadot"],
                   help="LQR: largest alphadot, rad/s (default %g)" % DEFAULT_MAX["alphadot"])
    d.add_argument("--max-torque", type=positive, default=DEFAULT_MAX["M_u"],
                   help="LQR: largest M_u, N m (default %g)" % DEFAULT_MAX["M_u"])
    add_compensation_options(d)
    r = d.add_argument_group("robust design over a campaign's distribution (docs/campaign.md)")
    r.add_argument("--robust", metavar="CAMPAIGN",
                   help="instead of one design on the nominal cart: the gains (the campaign's scaled) and "
                        "dither that maximize the campaign's success rate, model-only runs on a Dask cluster; "
                        "writes DIR/robust.txt and DIR/robust-campaign.toml (to check it on the HIL)")
    r.add_argument("--robust-runs", type=_at_least_one, metavar="N",
                   help="samples per candidate (default: the campaign's runs)")
    r.add_argument("--workers", type=_at_least_one, metavar="N",
                   help="worker processes of the local cluster (default: one per core)")
    r.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask cluster's scheduler instead")
    r.add_argument("--out", metavar="DIR", help="output directory (default: campaign-output/NAME)")
    r.add_argument("--elf", help="firmware ELF (default: firmware/build/gyrocart.elf)")
    d.set_defaults(func=cmd_design)

    s = command(sub, "simulate", "nonlinear simulation to CSV/JSON and PNG",
                "The nonlinear equations of motion from an initial roll and precession under "
                "a gain set; with --plant the HIL plant instead (motors, H-bridge, 1 ms hold). "
                "Reports when the cart fell, if it did.",
                ["gyrocart model simulate --K-alpha -0.1434 --C-alpha 0.0558 --K-phi 3.18 "
                 "--out run.csv --png run.png"])
    common(s)
    s.add_argument("--phi0", type=finite, default=2.0, help="initial roll, deg (default 2)")
    s.add_argument("--alpha0", type=finite, default=25.0, help="initial precession, deg (default 25)")
    s.add_argument("--phidot0", type=finite, default=0.0, help="deg/s")
    s.add_argument("--alphadot0", type=finite, default=0.0, help="deg/s")
    s.add_argument("--psidot", type=finite, help="turn rate, rad/s (default: from the cart's track)")
    s.add_argument("--sigma", type=finite, help="speed of the wheelbase midpoint, m/s (default: from the cart)")
    s.add_argument("--duration", type=positive, default=5.0, metavar="S",
                   help="S seconds of the cart's (simulated) time (default 5)")
    s.add_argument("--dt", type=positive, default=0.001, help="output sample interval, s (default 0.001)")
    s.add_argument("--plant", action="store_true",
                   help="run the HIL Plant instead: motors, LMD18201, 1 ms zero-order hold (--dt is the tick)")
    s.add_argument("--sensors", action="store_true", help="with --plant: feed back quantized encoder readings")
    s.add_argument("--out", help="trajectory file, .csv or .json")
    s.add_argument("--png", help="plot file")
    s.set_defaults(func=cmd_simulate)

    sr = command(sub, "speeds", "the flywheel speeds at which a gain set is stable (exact test)",
                 "The ranges of flywheel speed in which the exact test passes for one gain set.",
                 ["gyrocart model speeds --K-alpha -0.1434 --C-alpha 0.0558 --K-phi 3.18"])
    common(sr)
    sr.add_argument("--psidot", type=finite, default=0.0, help="turn rate, rad/s (default 0)")
    sr.add_argument("--max-rpm", type=rpm, help="search up to this speed (default: twice the cart's)")
    sr.set_defaults(func=cmd_speeds)

    sc = command(sub, "schedule", "gains scheduled on flywheel speed, checked densely",
                 "Design gains at flywheel speeds from the arming speed to the top speed (LQR at "
                 "each point), interpolated linearly as the firmware does, and check damping "
                 "and decay at every --step-rpm. Exit status 5 when the schedule fails the check.",
                 ["gyrocart model schedule --min-rpm 2000 --png schedule.png"])
    common(sc, gains_required=False)
    sc.add_argument("--min-rpm", type=rpm, default=2000.0, help="arming speed, the lowest point (default 2000)")
    sc.add_argument("--max-rpm", type=rpm, help="top speed (default: the cart file's speed)")
    sc.add_argument("--zeta", type=finite, default=0.25, help="least damping ratio required (default 0.25)")
    sc.add_argument("--decay", type=finite, default=0.5, help="every pole's real part <= -DECAY, 1/s (default 0.5)")
    sc.add_argument("--points", type=int, default=2, help="points to start from (default 2)")
    sc.add_argument("--max-points", type=int, default=4, help="at most this many points (default 4: the firmware's table)")
    sc.add_argument("--no-refine", action="store_true", help="do not add points where the check fails")
    sc.add_argument("--step-rpm", type=positive, default=5.0, help="dense check spacing, rpm (default 5)")
    sc.add_argument("--psidot", type=finite, default=0.0, help="turn rate, rad/s (default 0)")
    for name, unit, dflt in (("phi", "deg", 2.0), ("alpha", "deg", 30.0), ("phidot", "deg/s", 30.0)):
        sc.add_argument("--max-%s" % name, type=positive, default=dflt, help="LQR: largest %s, %s (default %g)" % (name, unit, dflt))
    sc.add_argument("--max-alphadot", type=positive, default=3.0, help="LQR: largest alphadot, rad/s (default 3)")
    sc.add_argument("--max-torque", type=positive, default=0.5, help="LQR: largest M_u, N m (default 0.5)")
    sc.add_argument("--png", help="plot: least damping and largest real part against speed, fixed vs schedule")
    sc.set_defaults(func=cmd_schedule)

    f = command(sub, "figures", "Figures 3-7 of the paper from the nonlinear model",
                "The paper's Figures 3 to 7 recomputed with the nonlinear model for a cart "
                "file, written as PNG files into --out.",
                ["gyrocart model figures --out figures"])
    common(f, gains_required=False)
    f.add_argument("--out", required=True, help="directory for figure3.png .. figure7.png")
    f.set_defaults(func=cmd_figures)


def _gains(args):
    return Gains(args.K_alpha, args.C_alpha, args.K_phi, args.K_phidot)


def _finite(o):
    """JSON has no nan/inf: write null for them (e.g. alpha_n when K_alpha = 0)."""
    if isinstance(o, float):
        return o if math.isfinite(o) else None
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if hasattr(o, "as_dict"):
        return _finite(o.as_dict())
    return o


def _emit(args, obj, text):
    if getattr(args, "json", False):
        print(json.dumps(_finite(obj), indent=2, allow_nan=False, default=_jsonable))
    else:
        print(text)


def _jsonable(o):
    if hasattr(o, "as_dict"):
        return o.as_dict()
    if hasattr(o, "tolist"):
        return o.tolist()
    raise TypeError(repr(o))


def _fmt_poles(an):
    return ", ".join("%.4g%+.4gj" % (re, im) for re, im in an["poles"])


def _analysis_text(an):
    lines = ["cart %s (%s gyro), psidot = %g rad/s, %s" % (an["cart"], an["configuration"], an["psidot"], an["model"]),
             "gains: " + ", ".join("%s = %g" % kv for kv in an["gains"].items()),
             "paper's conditions (necessary only):"]
    for c in an["paper_conditions"]:
        lines.append("  %-5s %-62s %s  (%.5g vs %.5g)" % (c["eq"], c["condition"], "holds" if c["holds"] else "FAILS",
                                                          c["value"], c["bound"]))
    co = an["coefficients"]
    lines.append("characteristic polynomial: s^4 + %.5g s^3 + %.5g s^2 + %.5g s + %.5g" % (co["a3"], co["a2"], co["a1"], co["a0"]))
    lines.append("exact test (Routh-Hurwitz): %s  (Delta = %.5g)" % ("STABLE" if an["stable"] else "UNSTABLE", an["hurwitz_delta"]))
    lines.append("poles: " + _fmt_poles(an))
    lines.append("min damping %.3f, decay rate %.4g 1/s" % (an["min_damping"], an["decay_rate"]))
    w = an["kphi_window"]
    lines.append("stable K_phi window: " + ("(%.5g, %.5g) N m/rad" % tuple(w) if w else "none for these K_alpha, C_alpha"))
    gm = an["gain_margins"]
    for k, v in gm.items():
        lines.append("  %s may be scaled by %s" % (k, "nothing (unstable)" if v is None else "(%s, %s)" % (
            "<1e-3" if v[0] is None else "%.4g" % v[0], ">1e3" if v[1] is None else "%.4g" % v[1])))
    ct = an["critical_turn_rate"]
    lines.append("critical turn rate: %s rad/s positive, %s rad/s negative" % tuple(
        "none" if v is None else "%.4g" % v for v in (ct["positive"], ct["negative"])))
    m = an["motor"]
    lines.append("gimbal motor: C_m = %.4g N m s/rad (C_alpha to command %.4g), N^2 J_m = %.3g kg m^2 in k5"
                 % (m["C_m"], m["C_alpha_commanded"], m["reflected_inertia"]))
    lines += ["note: " + n for n in an.get("notes", [])]
    return "\n".join(lines)


def _friction_text(pr):
    """The friction analysis under the linear one: the one-line verdict, then how it was found."""
    from .describing import summary_line
    lines = [summary_line(pr)]
    lc = pr["limit_cycle"]
    if lc is not None:
        fh = lc["first_harmonic"]
        if fh is None:
            lines.append("  found by continuation in the observer's limit from 0 (harmonic balance, %d odd harmonics)"
                         % lc["harmonics"])
        else:
            how = ("refined by harmonic balance (%d odd harmonics%s)" % (
                lc["harmonics"], ", followed from the observer's limit 0" if lc.get("found_by") else "")
                if lc["harmonic_balance"]
                   else "first harmonic only: the harmonic balance did not converge, the period may be short by a third")
            lines.append("  first harmonic: alpha +-%.3g deg, period %.3g s; %s" % (
                fh["alpha_amplitude_deg"], fh["period"], how))
        if lc.get("near_resolution"):
            lines.append("  alpha +-%.2g gimbal counts: at the encoders' resolution the quantization (not in the loop) "
                         "decides the motion; the plant's may be larger" % lc["alpha_counts"])
    ob = pr.get("observer")
    if ob is not None:
        peak = "" if lc is None or "observer_peak" not in lc else (
            "; its estimate in the cycle peaks at %.3g N m%s" % (lc["observer_peak"], " (clamped)"
                                                                  if lc.get("observer_clamped") else ""))
        lines.append("  disturbance observer %g Hz, limit %g N m, model k5 %.4g kg m^2 (%s; in discrete time it acts "
                     "as %.4g)%s" % (ob["hz"], ob["limit"], ob["k5"], "the plant's" if ob["model_is_plant"]
                                     else "not the plant's", ob["k5_eff"], peak))
        lines.append("  the observer's limit: %s" % ob["clamp"])
    fr = pr["friction"]
    lines.append("  gimbal friction %.4g N m, width %.4g rad/s at the gimbal axis; compensation %s" % (
        fr["coulomb_Nm"], fr["width_rad_s"], ", ".join("%s %g" % kv for kv in pr["compensation"].items())
        if pr["compensation_active"] else "none"))
    if pr["dither_rate_amplitude"] is not None:
        lines.append("  the dither moves the gimbal at +-%.3g rad/s: the friction averaged over it" % pr["dither_rate_amplitude"])
    lines.append("  loop: " + "; ".join(pr["included"]))
    return lines


def cmd_analyze(args):
    from .describing import loop_stability, predict
    from .linear import analyze
    cart = load_cart(args.cart)
    G = _gains(args)
    an = analyze(cart, G, args.psidot, args.order)
    comp = compensation_from(args)
    an["loop"] = loop_stability(cart, G, comp, rate_cutoff_hz=args.rate_cutoff, psidot=args.psidot)
    an["friction_cycle"] = predict(cart, G, comp, rate_cutoff_hz=args.rate_cutoff, psidot=args.psidot)
    _emit(args, an, "\n".join([_analysis_text(an)] + _loop_text(an["loop"]) + _friction_text(an["friction_cycle"])))


def _loop_text(lp):
    """The linearized loop through the actuator (describing.loop_stability) under the ideal law's analysis."""
    what = "sensors, %s, the 1 ms tick" % ("rate filter %g Hz" % lp["rate_cutoff_hz"] if lp["rate_cutoff_hz"]
                                          else "no rate filter")
    ob = lp["observer"]
    if ob is not None:
        what += ", disturbance observer %g Hz" % ob["hz"]
    lines = ["loop through the actuator (%s; no friction): %s, slow poles %s" % (
        what, "STABLE" if lp["stable"] else "UNSTABLE",
        ", ".join("%.4g%+.4gj" % (re, im) for re, im in lp["slow_poles"])),
        "  min damping %.3f, decay rate %.4g 1/s" % (lp["min_damping"], lp["decay_rate"])]

    def rng(v):
        return "nothing (unstable)" if v is None else "(%s, %s)" % (
            "<1e-3" if v[0] is None else "%.4g" % v[0], ">1e3" if v[1] is None else "%.4g" % v[1])
    lines.append("  gains may be scaled by: " + ", ".join("%s %s" % (k, rng(v)) for k, v in lp["gain_margins"].items()))
    if ob is not None:
        lines.append("  the observer's model k5 may be scaled by %s" % rng(ob["k5_margin"]))
    down = lp["stable_down_to_rpm"]
    if down is not None:
        lines.append("  stable with the flywheel slowed from %.0f down to %.0f rpm%s" % (
            lp["wheel_rpm"], down, " (the observer's H kept at %.0f rpm, as the firmware's obs_h)" % lp["wheel_rpm"]
            if ob is not None else ""))
    return lines


def cmd_friction_study(args):
    import sys
    from . import friction_study as S
    cart = load_cart(args.cart)

    def progress(done, total, what):
        sys.stderr.write("\r\x1b[Kfriction-study: run %d of %d: %s" % (done + 1, total, what))
        sys.stderr.flush()

    res = S.study(cart, progress=progress, plants=S.QUICK_PLANTS if args.quick else S.PLANTS)
    sys.stderr.write("\r\x1b[K")
    _emit(args, res, S.table(res))


def _at_least_one(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError("%r is not a whole number" % text) from None
    if v < 1:
        raise argparse.ArgumentTypeError("at least 1, got %d" % v)
    return v


def _alpha_rungs():
    try:
        from .designcheck import ALPHA_RUNGS_DEG
    except ImportError:
        return ()
    return ALPHA_RUNGS_DEG


ROBUST_ONLY = ("robust_runs", "workers", "scheduler", "out", "elf")


def cmd_design(args):
    from . import design
    if args.robust:
        return _design_robust(args)
    given = [o for o in ROBUST_ONLY if getattr(args, o) is not None]
    if given:
        raise UsageError("--%s is for --robust CAMPAIGN" % given[0].replace("_", "-"))
    cart = load_cart(args.cart)
    if args.method == "place":
        if not args.poles:
            raise UsageError("--method place needs --poles")
        try:
            poles = [complex(p.strip().replace(" ", "")) for p in args.poles.split(",")]
        except ValueError:
            raise UsageError("--poles: cannot read %r (example: -60,-8,-6+3j,-6-3j)" % args.poles) from None
        res = design.place(cart, poles, args.phidot_gain, args.psidot)
    from ..progress import progress
    from .comp_args import compensation_from
    from .designcheck import ALPHA_RUNGS_DEG, comparison_lines, design_on_rungs, designable
    from .wheelspeeds import flywheel_params
    if args.method == "place":
        rungs, designs = [None], {None: res}
    else:
        # not given: the alpha weight is stepped down while the set does worse than the defaults
        rungs = ALPHA_RUNGS_DEG if args.max_alpha is None else [args.max_alpha]
        def one(a):
            maxima = dict(phi=math.radians(args.max_phi), alpha=math.radians(a), phidot=math.radians(args.max_phidot),
                          alphadot=args.max_alphadot, M_u=args.max_torque)
            return design.lqr(cart, maxima, args.phidot_gain, args.psidot)
        designs = designable(rungs, one)          # a weight without a design is left out
        rungs = list(designs)
    rung, checked = design_on_rungs(cart, lambda a: Gains(**designs[a]["gains"]), rungs, compensation_from(args),
                                    args.psidot, progress=progress)
    res = designs[rung]
    G = Gains(**res["gains"])
    res.update(checked)
    res["flywheel"] = flywheel_params(cart, G, args.psidot)
    at_rest = res["check"]["at_rest"]
    lines = _analysis_text(res["analysis"]).splitlines()
    # the nonlinear check next to the linear verdict and the poles
    at = next(i for i, l in enumerate(lines) if l.startswith("poles:")) + 1
    lines[at:at] = ["on the nonlinear plant (%s): %s" % (_check_conditions(res["check"]), res["check"]["verdict"])]
    text = "\n".join(["method: %s" % res["method"],
                      "result: %s" % ("at rest" if at_rest else "does NOT come to rest (" + res["check"]["verdict"]
                                      + "): the linear test's STABLE is not enough")]
                     + design.placement_lines(res) + lines
                     + [_compensation_text(res)] + comparison_lines(res) + [_flywheel_text(res["flywheel"])])
    _emit(args, res, text)
    return exits.OK if at_rest else exits.CHECK_FAILED


def _design_robust(args):
    """--robust CAMPAIGN: the campaign package's search (campaign.robust), its answer as a
    design: the gains, the compensation, and the command that sets them on the cart."""
    from ..campaign.cli import robust_design
    from .comp_args import compensation_from
    if args.method == "place" or args.poles or args.phidot_gain or compensation_from(args) is not None:
        raise UsageError("--robust CAMPAIGN searches around the campaign's own gains and compensation: "
                         "not with --method place, --poles, --phidot-gain or the compensation options")
    r = robust_design(args.robust, runs=args.robust_runs, workers=args.workers, scheduler=args.scheduler,
                      out=args.out, elf=args.elf)
    res, best = r["result"], r["result"]["best"]
    g, comp = r["gains"], r["compensation"]
    camp_cart = r["cart_path"]
    push = "gyrocart design --cart %s --gains %s --dither %.6g --dither-ticks %d" % (
        shlex.quote(camp_cart), ",".join("%s=%.6g" % (k, g[k]) for k in ("K_alpha", "C_alpha", "K_phi", "K_phidot")
                                          if k in g), comp.dither, comp.dither_ticks)
    if comp.coulomb or comp.viscous:
        push += " --ff-coulomb %.6g --ff-width %.6g --ff-viscous %.6g" % (comp.coulomb, comp.width, comp.viscous)
    if comp.observer_hz:     # (not given: off - options given are the whole compensation)
        push += " --observer-hz %d --observer-max %.6g" % (comp.observer_hz, comp.observer_max)
    text = r["text"] + "\n  set it on the cart: %s --push" % push
    out = dict(method="robust", campaign=args.robust, gains=g, compensation=comp.as_dict(),
               fresh=res["stage2"][best], campaigns_own=res["stage2"][0],
               candidates=len(res["candidates"]), campaign_file=r["campaign_file"], push_command=push + " --push")
    _emit(args, out, text)
    return exits.OK


def _check_conditions(c):
    return "friction, quantized sensors, %g Hz rate filter; from phi %g deg, alpha %g deg, %g s" % (
        c["rate_cutoff_hz"], c["phi0_deg"], c["alpha0_deg"], c["duration_s"])


def _compensation_text(res):
    from .designcheck import compensation_lines
    return "\n".join(compensation_lines(res))


def _flywheel_text(f):
    return ("flywheel, firmware parameters from the cart file: wheel_rpm %d, wheel_arm %d, wheel_sag %d "
            "(the gains are stable down to %.0f rpm)" % (f["wheel_rpm"], f["wheel_arm"], f["wheel_sag"],
                                                        f["stable_down_to_rpm"]))


def cmd_simulate(args):
    import numpy as np
    from .dynamics import STATE, simulate
    cart = load_cart(args.cart)
    if args.dt > args.duration:
        raise UsageError("need 0 < --dt <= --duration")
    if args.duration / args.dt > MAX_SAMPLES:
        raise UsageError("--duration %g at --dt %g is %d samples, more than %d: a shorter "
                         "--duration or a larger --dt" % (args.duration, args.dt,
                                                          args.duration / args.dt, MAX_SAMPLES))
    if args.out and os.path.splitext(args.out)[1].lower() not in (".csv", ".json"):
        raise UsageError("--out must end in .csv or .json")
    output_file(args.out, "--out")
    output_file(args.png, "--png")
    x0 = [math.radians(v) for v in (args.phi0, args.alpha0, args.phidot0, args.alphadot0)]
    G = _gains(args)
    pd = cart.psidot if args.psidot is None else args.psidot
    sg = cart.sigma if args.sigma is None else args.sigma
    extra = {}
    if args.plant:
        from .closedloop import run
        r = run(cart, G, x0, args.duration, dt=args.dt, psidot=pd, sigma=sg, sensors=args.sensors)
        t, X, fell = r["t"], r["X"][:, :4], r["fell"]
        extra = dict(Omega_rpm=r["X"][:, 4] * 60 / (2 * math.pi), duty_gimbal=r["duty_gimbal"], i_gimbal=r["i_gimbal"])
    elif args.sensors:
        raise UsageError("--sensors needs --plant")
    else:
        t, X, fell = simulate(cart, G, x0, args.duration, dt=args.dt, psidot=pd, sigma=sg)
    cols = ["t"] + list(STATE)
    deg = np.degrees(X)
    if args.out:
        ext = os.path.splitext(args.out)[1].lower()
        try:
            fh = open(args.out, "w", newline="")
        except OSError as exc:
            raise OutputFileError("--out %s: cannot write: %s" % (args.out, exc.strerror)) from None
        with fh:
            ok = np.isfinite(X[:, 0])
            if ext == ".csv":
                w = csv.writer(fh)
                w.writerow(["t_s", "phi_deg", "alpha_deg", "phidot_deg_s", "alphadot_deg_s"] + list(extra))
                for i in np.nonzero(ok)[0]:
                    w.writerow(["%.6g" % t[i]] + ["%.9g" % v for v in deg[i]] + ["%.9g" % extra[k][i] for k in extra])
            else:
                json.dump(_finite(dict(units=dict(t="s", phi="deg", alpha="deg", phidot="deg/s", alphadot="deg/s",
                                                  Omega_rpm="rpm", duty_gimbal="signed duty", i_gimbal="A"),
                                       t=t[ok].tolist(), **{n: deg[ok, j].tolist() for j, n in enumerate(STATE)},
                                       **{k: v[ok].tolist() for k, v in extra.items()})), fh)
    if args.png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
        a1.plot(t, deg[:, 1]); a1.set_ylabel("alpha (deg)"); a1.grid(True, alpha=0.3)
        a2.plot(t, deg[:, 0]); a2.set_ylabel("phi (deg)"); a2.set_xlabel("time (s)"); a2.grid(True, alpha=0.3)
        fig.suptitle("%s gyro, %s, psidot = %g rad/s%s" % (cart.configuration, G.label(), pd,
                     "" if fell is None else ", fell at %.2f s" % fell), fontsize=9)
        fig.tight_layout(); fig.savefig(args.png, dpi=110); plt.close(fig)
    last = np.where(np.isfinite(X[:, 0]))[0][-1]
    summary = dict(cart=cart.source, gains=G.as_dict(), psidot=pd, sigma=sg, x0_deg=[args.phi0, args.alpha0, args.phidot0, args.alphadot0],
                   duration=args.duration, fell_at=fell, final_t=float(t[last]),
                   final_deg=dict(zip(STATE, [float(v) for v in deg[last]])), out=args.out, png=args.png)
    text = "%s: %s; final at t = %.3f s: phi = %.4g deg, alpha = %.4g deg" % (
        cart.source, "fell/ran away at %.3f s" % fell if fell is not None else "stayed up", t[last], deg[last, 0], deg[last, 1])
    _emit(args, summary, text)


def cmd_figures(args):
    from .figures import make_figures
    cart = load_cart(args.cart)
    gains = None
    given = [args.K_alpha, args.C_alpha, args.K_phi]
    if any(v is not None for v in given):
        if any(v is None for v in given):
            raise UsageError("give all of --K-alpha, --C-alpha, --K-phi, or none")
        gains = _gains(args)
    output_dir(args.out, "--out")
    paths, figs = make_figures(cart, args.out, gains)
    res = {str(n): dict(path=paths[n], title=f["title"], runs=[dict(label=r["label"], gains=r["gains"].as_dict(),
           psidot=r["psidot"], fell_at=r["fell"]) for r in f["runs"]]) for n, f in figs.items()}
    text = "\n".join("figure %d: %s  (%s)" % (n, paths[n], "; ".join(
        "%s: %s" % (r["label"], "fell at %.2f s" % r["fell"] if r["fell"] is not None else "stayed up") for r in f["runs"]))
        for n, f in figs.items())
    _emit(args, res, text)


def cmd_speeds(args):
    from .schedule import stable_speed_range
    cart = load_cart(args.cart)
    G = _gains(args)
    hi = args.max_rpm if args.max_rpm is not None else 2.0 * cart.Omega * 30.0 / math.pi
    rng = stable_speed_range(cart, G, 0.0, hi, args.psidot)
    res = dict(cart=cart.source, gains=G.as_dict(), psidot=args.psidot, searched_rpm=[0.0, hi],
               stable_rpm=[list(r) for r in rng])
    text = "%s, %s: stable at %s (searched 0 .. %g rpm)" % (cart.source, G.label(), ", ".join(
        "%.1f .. %.1f rpm" % r for r in rng) if rng else "no speed", hi)
    _emit(args, res, text)


def schedule_maxima(args):
    return dict(phi=math.radians(args.max_phi), alpha=math.radians(args.max_alpha),
                phidot=math.radians(args.max_phidot), alphadot=args.max_alphadot, M_u=args.max_torque)


def schedule_summary(cart, res, fixed=None, fixed_check=None):
    """JSON-ready summary of design_schedule()'s result (also used by the tuner)."""
    chk = res["check"]
    out = dict(cart=cart.source, ok=res["ok"], rpm_lo=res["rpm_lo"], rpm_hi=res["rpm_hi"],
               zeta=res["zeta"], decay=res["decay"],
               points=[dict(rpm=r, **G.as_dict()) for r, G in res["points"]],
               check={k: chk[k] for k in ("ok", "speeds_checked", "step_rpm", "stable_everywhere", "min_damping",
                                          "min_damping_rpm", "max_real", "max_real_rpm", "failing")},
               history=res["history"])
    from .schedule import hold_floor
    out["hold_stable_down_to_rpm"] = hold_floor(cart, res["points"])
    if fixed is not None:
        out["fixed"] = dict(gains=fixed.as_dict(), **{k: fixed_check[k] for k in (
            "ok", "stable_everywhere", "min_damping", "min_damping_rpm", "max_real", "max_real_rpm", "failing")})
    return out


def cmd_schedule(args):
    from . import schedule as S
    cart = load_cart(args.cart)
    given = [args.K_alpha, args.C_alpha, args.K_phi]
    if any(v is not None for v in given) and any(v is None for v in given):
        raise UsageError("give all of --K-alpha, --C-alpha, --K-phi (the fixed set to compare), or none")
    maxima = schedule_maxima(args)
    output_file(args.png, "--png")
    hi = args.max_rpm if args.max_rpm is not None else cart.Omega * 30.0 / math.pi
    if args.max_points > S.MAX_POINTS_FIRMWARE:
        print("note: the firmware holds at most %d points" % S.MAX_POINTS_FIRMWARE)
    res = S.design_schedule(cart, args.min_rpm, hi, args.zeta, args.decay, args.max_points, args.points,
                            maxima, args.step_rpm, args.psidot, refine=not args.no_refine)
    # the fixed set to compare: as given, else the LQR design at the top speed
    fixed = _gains(args) if given[0] is not None else S.design_point(cart, hi, maxima, psidot=args.psidot)
    fchk = S.check_schedule(cart, [(hi, fixed)], args.min_rpm, hi, args.zeta, args.decay, args.step_rpm, args.psidot)
    out = schedule_summary(cart, res, fixed, fchk)
    out["fixed"]["stable_rpm"] = [list(r) for r in S.stable_speed_range(cart, fixed, 0.0, 2 * hi, args.psidot)]
    if args.png:
        S.plot(cart, args.png, fixed, res["points"], args.min_rpm, hi, args.zeta, args.decay, psidot=args.psidot,
               fixed_label="fixed (%s)" % fixed.label())
        out["png"] = args.png
    lines = ["%s: schedule %g .. %g rpm, damping >= %g, real parts <= -%g 1/s, checked every %g rpm" % (
        cart.source, args.min_rpm, hi, args.zeta, args.decay, args.step_rpm)]
    for p in out["points"]:
        lines.append("  %6.0f rpm  K_alpha %.5g  C_alpha %.5g  K_phi %.5g  K_phidot %.5g" % (
            p["rpm"], p["K_alpha"], p["C_alpha"], p["K_phi"], p["K_phidot"]))
    c = out["check"]
    lines.append("schedule: %s (%d speeds; least damping %.3f at %g rpm, largest real part %.3g at %g rpm)" % (
        "PASSES" if c["ok"] else "FAILS at " + ", ".join("%g..%g rpm" % tuple(f) for f in c["failing"]),
        c["speeds_checked"], c["min_damping"], c["min_damping_rpm"], c["max_real"], c["max_real_rpm"]))
    if out["hold_stable_down_to_rpm"] is not None:
        lines.append("below %g rpm the lowest point's gains (held) stay stable down to %.0f rpm" % (
            args.min_rpm, out["hold_stable_down_to_rpm"]))
    f = out["fixed"]
    lines.append("fixed %s: %s; stable at %s" % (fixed.label(), "passes" if f["ok"] else "FAILS at " + ", ".join(
        "%g..%g rpm" % tuple(x) for x in f["failing"]), ", ".join("%.0f..%.0f rpm" % tuple(r) for r in f["stable_rpm"]) or "no speed"))
    _emit(args, out, "\n".join(lines))
    return exits.OK if res["ok"] else exits.CHECK_FAILED
