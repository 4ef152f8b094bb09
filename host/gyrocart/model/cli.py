"""`gyrocart model ...`: analyze, design, simulate, figures.  Every subcommand takes --json."""

import argparse
import csv
import json
import math
import os

from ..errors import UsageError
from .cart import SCALED_CART, load_cart
from .gains import Gains


def register(subparsers):
    p = subparsers.add_parser("model", help="plant model: stability analysis, gain design, simulation, figures",
                              description="The paper's plant model of the gyro cart.")
    sub = p.add_subparsers(dest="model_command", metavar="SUBCOMMAND")
    p.set_defaults(func=lambda a: _help(p))

    def common(sp, gains=True, gains_required=True):
        sp.add_argument("--cart", default=SCALED_CART, help="cart TOML file (default: the shipped scaled cart)")
        sp.add_argument("--json", action="store_true", help="machine-readable output")
        if gains:
            sp.add_argument("--K-alpha", type=float, required=gains_required, help="N m/rad (stable needs < 0)")
            sp.add_argument("--C-alpha", type=float, required=gains_required, help="N m s/rad")
            sp.add_argument("--K-phi", type=float, required=gains_required, help="N m/rad")
            sp.add_argument("--K-phidot", type=float, default=0.0, help="N m s/rad (not in the paper; default 0)")

    a = sub.add_parser("analyze", help="paper's conditions, exact test, poles, margins, K_phi window")
    common(a)
    a.add_argument("--psidot", type=float, help="turn rate, rad/s (default: from the cart's track)")
    a.add_argument("--order", type=int, choices=(1, 2), default=1,
                   help="1: eq (27) corrected; 2: plus the psidot^2 terms")
    a.set_defaults(func=cmd_analyze)

    d = sub.add_parser("design", help="gains from poles or LQR weights, checked by the exact test")
    common(d, gains=False)
    d.add_argument("--method", choices=("lqr", "place"), default="lqr")
    d.add_argument("--poles", help="four poles for --method place, e.g. '-60,-8,-6+3j,-6-3j'")
    d.add_argument("--phidot-gain", action="store_true", help="also use a phidot gain (4 gains)")
    d.add_argument("--psidot", type=float, default=0.0, help="design turn rate, rad/s")
    for name, unit, dflt in (("phi", "deg", 2.0), ("alpha", "deg", 30.0), ("phidot", "deg/s", 30.0)):
        d.add_argument("--max-%s" % name, type=float, default=dflt, help="LQR: largest %s, %s (default %g)" % (name, unit, dflt))
    d.add_argument("--max-alphadot", type=float, default=3.0, help="LQR: largest alphadot, rad/s (default 3)")
    d.add_argument("--max-torque", type=float, default=0.5, help="LQR: largest M_u, N m (default 0.5)")
    d.set_defaults(func=cmd_design)

    s = sub.add_parser("simulate", help="nonlinear simulation to CSV/JSON and PNG")
    common(s)
    s.add_argument("--phi0", type=float, default=2.0, help="initial roll, deg (default 2)")
    s.add_argument("--alpha0", type=float, default=25.0, help="initial precession, deg (default 25)")
    s.add_argument("--phidot0", type=float, default=0.0, help="deg/s")
    s.add_argument("--alphadot0", type=float, default=0.0, help="deg/s")
    s.add_argument("--psidot", type=float, help="turn rate, rad/s (default: from the cart's track)")
    s.add_argument("--sigma", type=float, help="speed of the wheelbase midpoint, m/s (default: from the cart)")
    s.add_argument("--duration", type=float, default=5.0, help="s (default 5)")
    s.add_argument("--dt", type=float, default=0.001, help="output sample interval, s (default 0.001)")
    s.add_argument("--out", help="trajectory file, .csv or .json")
    s.add_argument("--png", help="plot file")
    s.set_defaults(func=cmd_simulate)

    f = sub.add_parser("figures", help="Figures 3-7 of the paper from the nonlinear model")
    common(f, gains_required=False)
    f.add_argument("--out", required=True, help="directory for figure3.png .. figure7.png")
    f.set_defaults(func=cmd_figures)


def _help(p):
    p.print_help()
    return 2


def _gains(args):
    return Gains(args.K_alpha, args.C_alpha, args.K_phi, args.K_phidot)


def _emit(args, obj, text):
    if args.json:
        print(json.dumps(obj, indent=2, allow_nan=False, default=_jsonable))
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
    return "\n".join(lines)


def cmd_analyze(args):
    from .linear import analyze
    cart = load_cart(args.cart)
    an = analyze(cart, _gains(args), args.psidot, args.order)
    _emit(args, an, _analysis_text(an))


def cmd_design(args):
    from . import design
    cart = load_cart(args.cart)
    if args.method == "place":
        if not args.poles:
            raise UsageError("--method place needs --poles")
        try:
            poles = [complex(p.strip().replace(" ", "")) for p in args.poles.split(",")]
        except ValueError:
            raise UsageError("--poles: cannot read %r (example: -60,-8,-6+3j,-6-3j)" % args.poles) from None
        res = design.place(cart, poles, args.phidot_gain, args.psidot)
    else:
        maxima = dict(phi=math.radians(args.max_phi), alpha=math.radians(args.max_alpha),
                      phidot=math.radians(args.max_phidot), alphadot=args.max_alphadot, M_u=args.max_torque)
        res = design.lqr(cart, maxima, args.phidot_gain, args.psidot)
    text = "method: %s\n%s" % (res["method"], _analysis_text(res["analysis"]))
    _emit(args, res, text)


def cmd_simulate(args):
    import numpy as np
    from .dynamics import STATE, simulate
    cart = load_cart(args.cart)
    if args.duration <= 0 or args.dt <= 0 or args.dt > args.duration:
        raise UsageError("need 0 < --dt <= --duration")
    x0 = [math.radians(v) for v in (args.phi0, args.alpha0, args.phidot0, args.alphadot0)]
    G = _gains(args)
    pd = cart.psidot if args.psidot is None else args.psidot
    sg = cart.sigma if args.sigma is None else args.sigma
    t, X, fell = simulate(cart, G, x0, args.duration, dt=args.dt, psidot=pd, sigma=sg)
    cols = ["t"] + list(STATE)
    deg = np.degrees(X)
    if args.out:
        ext = os.path.splitext(args.out)[1].lower()
        if ext not in (".csv", ".json"):
            raise UsageError("--out must end in .csv or .json")
        with open(args.out, "w", newline="") as fh:
            if ext == ".csv":
                w = csv.writer(fh)
                w.writerow(["t_s", "phi_deg", "alpha_deg", "phidot_deg_s", "alphadot_deg_s"])
                for i in range(len(t)):
                    if np.isfinite(X[i, 0]):
                        w.writerow(["%.6g" % t[i]] + ["%.9g" % v for v in deg[i]])
            else:
                ok = np.isfinite(X[:, 0])
                json.dump(dict(units=dict(t="s", phi="deg", alpha="deg", phidot="deg/s", alphadot="deg/s"),
                               t=t[ok].tolist(), **{n: deg[ok, j].tolist() for j, n in enumerate(STATE)}), fh)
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
    paths, figs = make_figures(cart, args.out, gains)
    res = {str(n): dict(path=paths[n], title=f["title"], runs=[dict(label=r["label"], gains=r["gains"].as_dict(),
           psidot=r["psidot"], fell_at=r["fell"]) for r in f["runs"]]) for n, f in figs.items()}
    text = "\n".join("figure %d: %s  (%s)" % (n, paths[n], "; ".join(
        "%s: %s" % (r["label"], "fell at %.2f s" % r["fell"] if r["fell"] is not None else "stayed up") for r in f["runs"]))
        for n, f in figs.items())
    _emit(args, res, text)
