"""`gyrocart identify`: run the experiments on the cart, fit the model, write the cart file.

    gyrocart --port PORT identify [--experiment gimbal,flywheel | body] [--prior FILE]
                                  [--out FILE] [--plot DIR] [--recording FILE]
    gyrocart identify --from-recording FILE [--prior FILE] [--out FILE] [--plot DIR]
"""

import os
import sys

import numpy as np

from ..errors import InputFileError, UsageError
from ..helptext import command
from ..model.cart import SCALED_CART, load_cart
from ..outpaths import output_file
from ..progress import progress
from . import cartfile, mapping, plan

EXPERIMENTS = ("gimbal", "flywheel", "body")
DEFAULT = ("gimbal", "flywheel")
BODY_KEYS = ("phi", "alpha", "gimbal_duty", "wheel_duty", "wheel_count")    # body on its own: the cart balancing

DESCRIPTION = """\
Measures what the model of the cart depends on, fits the project's own model to it
and writes a cart file in the format of the prior, every identified value with its
1-sigma uncertainty and the experiment it came from instead of ASSUMED
(docs/identify.md).  identify never arms the cart to balance or saves a parameter:
the motors are driven only by the firmware's bounded MOTOR_TEST pulses and its own
spin-up, and Ctrl-C stops them (the gimbal braked, the flywheel coasting, the
spin-up parameters put back).  For gimbal and flywheel the cart must be in INIT
with the flywheel at rest; run `gyrocart bringup` first (the signs must be right).

gimbal (about %.0f s): the cart held upright, the flywheel at rest, the gimbal free.
%d MOTOR_TEST pulses of both signs, duty 35..200 of 799, 30..220 ms, each recorded
at 1 kHz with the firmware's capture.  Gives k5 (the cage's inertia about the
precession axis with the rotor's N^2 J_m: written as cage.I_C22), the gimbal
motor's torque constant K_t = K_e (the back-EMF damping and the torque per duty
together), its Coulomb friction tau_c and the width omega_c of the smoothed law.
b_m keeps its prior (the angle sees only the total damping, of which b_m is a small
part); R, N and the encoder's lines are read from the prior: measure R with an
ohmmeter and read N from the gearhead before.

flywheel (about %.0f s): the cart held upright, the gimbal held at its centre.  The
firmware's spin-up (ARM in INIT: SPINUP, never balancing) with wheel_ramp and wheel_kp
at their maxima and wheel_duty 500 (in RAM only, put back afterwards) drives the
flywheel at that fixed duty for %.0f s, then DISARM lets it coast; the tachometer's
edges recorded every %d ms or so (as the capture's buffer allows).  Gives I_G33 (wheel and rotor: written as
wheel.I_G33), the wheel motor's K_t = K_e, its viscous b_m and Coulomb tau_c
friction.  The flywheel then coasts to rest by itself (a minute or more).

body (about %.0f s, run on its own, after the other two): the cart balancing by
itself.  Arm it first (`gyrocart arm`: hold it upright, let go once it balances;
identify never arms), the flywheel at its wheel_rpm, and give the file the first
run wrote as --prior (the body's fit needs k5, the gimbal motor and I_G33 from
it).  The law's trim m2 steps %s duty (RAM only; put back to the
value found in every case, also on Ctrl-C or if the cart falls; the cart keeps
balancing); each step is recorded for %d ms at 1 kHz (tilt, gimbal angle, the
duties, the tachometer).  The Plant, driven open loop by the recorded duty,
gives the roll inertia J = k9 + k4 and the gravity term k7 g (written as body.I_B11
and body.d1: m_B and the other masses keep their priors).  Refused unless the cart
is BALANCING with the flywheel within 5 %% of wheel_rpm.""" % (
    plan.gimbal_seconds(), len(plan.gimbal_pulses()), plan.SPIN_S + plan.COAST_S, plan.SPIN_S,
    plan.WHEEL_DECIMATE, plan.body_seconds(), ", ".join("%+d" % v for v in plan.BODY_STEPS[:4]) + " (twice)",
    plan.BODY_RECORDS)


def register(sub):
    from ..tool.common import device_options
    p = command(sub, "identify", "measure the cart (gimbal, flywheel; body) and write its cart file",
                DESCRIPTION,
                ["gyrocart --port /dev/ttyUSB0 identify --prior my-cart.toml --out identified.toml "
                 "--plot identify-plots",
                 "gyrocart identify --experiment gimbal --port /dev/ttyUSB0",
                 "gyrocart arm && gyrocart identify --experiment body --prior identified.toml "
                 "--out identified-body.toml",
                 "gyrocart identify --from-recording run.npz --out identified.toml"],
                parents=[device_options()])
    p.add_argument("--experiment", default=",".join(DEFAULT), metavar="LIST",
                   help="which experiments, comma-separated: gimbal, flywheel, body (default "
                        "gimbal,flywheel, the gimbal first: it needs the flywheel at rest; body "
                        "on its own, the cart balancing; from a recording any set)")
    p.add_argument("--prior", metavar="FILE", default=None,
                   help="the cart file to start from, with your measured R, N, encoder lines and "
                        "supply voltage (default: the shipped scaled-cart.toml)")
    p.add_argument("--out", metavar="FILE", default="identified-cart.toml",
                   help="the identified cart file (default identified-cart.toml)")
    p.add_argument("--plot", metavar="DIR", help="write one PNG per experiment into DIR")
    p.add_argument("--recording", metavar="FILE",
                   help="also save what the experiments recorded (.npz), to fit again later")
    p.add_argument("--from-recording", metavar="FILE",
                   help="fit a saved recording instead of running the experiments (no cart needed)")
    p.add_argument("--answers", metavar="FILE",
                   help="read the answers to the prompts from FILE instead of standard input")
    p.set_defaults(func=run)


def _experiments(text):
    chosen = [e.strip() for e in text.split(",") if e.strip()]
    bad = [e for e in chosen if e not in EXPERIMENTS]
    if bad or not chosen:
        raise UsageError("--experiment: unknown %s; choose from %s" % (
            ", ".join(bad) or "(none)", ", ".join(EXPERIMENTS)))
    return [e for e in EXPERIMENTS if e in chosen]


def save_recording(path, recs):
    arrays = {}
    for i, s in enumerate(recs.get("gimbal", [])):
        arrays["gimbal_%03d_duty" % i] = np.asarray(s["duty"])
        arrays["gimbal_%03d_alpha" % i] = np.asarray(s["alpha"])
    for i, s in enumerate(recs.get("body", [])):
        for k in BODY_KEYS:
            arrays["body_%03d_%s" % (i, k)] = np.asarray(s[k])
    fw = recs.get("flywheel")
    if fw is not None:
        for k in ("ticks", "duty", "count"):
            arrays["flywheel_" + k] = np.asarray(fw[k])
        arrays["flywheel_ms"] = np.asarray(fw.get("ms") or 0)
    try:
        with open(path, "wb") as f:
            np.savez(f, **arrays)
    except OSError as exc:
        raise InputFileError("--recording %s: cannot write: %s" % (path, exc.strerror)) from None


def load_recording(path):
    try:
        z = np.load(path, allow_pickle=False)
        keys = set(z.files)
    except FileNotFoundError:
        raise InputFileError("%s: no such recording" % path) from None
    except (OSError, ValueError) as exc:
        raise InputFileError("%s: not a recording of gyrocart identify (%s)" % (path, exc)) from None
    recs = {}
    n = len([k for k in keys if k.startswith("gimbal_") and k.endswith("_duty")])
    if n:
        recs["gimbal"] = [dict(duty=z["gimbal_%03d_duty" % i], alpha=z["gimbal_%03d_alpha" % i])
                          for i in range(n)]
    n = len([k for k in keys if k.startswith("body_") and k.endswith("_phi")])
    if n:
        recs["body"] = [{k: z["body_%03d_%s" % (i, k)] for k in BODY_KEYS}
                        for i in range(n)]
    if "flywheel_count" in keys:
        ms = int(z["flywheel_ms"]) if "flywheel_ms" in keys else 0
        recs["flywheel"] = dict(ticks=z["flywheel_ticks"], duty=z["flywheel_duty"],
                                count=z["flywheel_count"], ms=ms or None)
    if not recs:
        raise InputFileError("%s: holds no recording of gyrocart identify" % path)
    return recs


def record(args, chosen):
    """Run the chosen experiments on the cart; {name: recording}."""
    from ..tool.common import open_cart
    from .run import Prompt, body_experiment, flywheel_experiment, gimbal_experiment
    answers = sys.stdin
    if args.answers:
        try:
            answers = open(args.answers)
        except OSError as exc:
            raise InputFileError("--answers %s: %s" % (args.answers, exc.strerror)) from None
    person = Prompt(answers, sys.stdout)
    recs = {}
    with open_cart(args) as cart:
        if "gimbal" in chosen:
            recs["gimbal"] = gimbal_experiment(cart, person)
            person.say("gimbal experiment done: %d pulses recorded" % len(recs["gimbal"]))
        if "flywheel" in chosen:
            recs["flywheel"] = flywheel_experiment(cart, person)
            person.say("flywheel experiment done; the flywheel coasts to rest by itself")
        if "body" in chosen:
            recs["body"] = body_experiment(cart, person)
            person.say("body experiment done: %d steps recorded, m2 put back; the cart still "
                       "balances (`gyrocart disarm` to stop)" % len(recs["body"]))
    return recs


def run(args):
    chosen = _experiments(args.experiment)
    output_file(args.out, "--out")
    if args.recording:
        output_file(args.recording, "--recording")
    if args.plot:
        from .plots import plot_dir
        plot_dir(args.plot)
    prior_path = args.prior or SCALED_CART
    prior = load_cart(prior_path)
    try:
        prior_text = open(prior_path).read()
    except OSError as exc:
        raise InputFileError("%s: %s" % (prior_path, exc.strerror)) from None
    if args.from_recording:
        recs = {k: v for k, v in load_recording(args.from_recording).items() if k in chosen}
        if not recs:
            raise InputFileError("%s: holds none of the experiments asked (%s)" % (
                args.from_recording, ", ".join(chosen)))
    else:
        if "body" in chosen and len(chosen) > 1:
            raise UsageError("--experiment: body runs on its own (the cart balancing, armed with "
                             "`gyrocart arm`), after gimbal and flywheel: give their file as --prior")
        recs = record(args, chosen)
        if args.recording:
            save_recording(args.recording, recs)
    results = fit_all(prior, recs)
    entries, _ = mapping.entries_for(prior, results.get("gimbal"), results.get("flywheel"),
                                     results.get("body"))
    header = ["Identified by `gyrocart identify` (%s experiment%s) from the prior %s." % (
        " and ".join(sorted(results)), "s" if len(results) > 1 else "", os.path.basename(prior_path)),
        "Each fitted value: +- its 1-sigma uncertainty (the fit's covariance, robust to residuals",
        "correlated in time: docs/identify.md); values no experiment determines keep the prior's."]
    text = cartfile.render(prior_text, entries, header)
    cartfile.write(args.out, text)
    if args.plot:
        plots_for(args.plot, prior, recs, results)
    print(summary(prior, results, args.out))
    return 0


def fit_all(prior, recs):
    """{experiment: FitResult}; the body's fit runs on the cart the other two identified
    (its k5, gimbal motor and I_G33), or on the prior's."""
    from . import body, flywheel, gimbal
    results = {}
    if "gimbal" in recs:
        progress("fitting the gimbal experiment (%d pulses)" % len(recs["gimbal"]))
        results["gimbal"] = gimbal.fit_gimbal(prior, recs["gimbal"])
    if "flywheel" in recs:
        progress("fitting the flywheel experiment")
        results["flywheel"] = flywheel.fit_flywheel(prior, recs["flywheel"])
    if "body" in recs:
        progress("fitting the body experiment (%d steps)" % len(recs["body"]))
        _, cart = mapping.entries_for(prior, results.get("gimbal"), results.get("flywheel"))
        results["body"] = body.fit_body(cart, recs["body"])
        results["body"].prior_cart = cart
    return results


def plots_for(directory, prior, recs, results):
    from . import body, flywheel, gimbal, plots
    if "gimbal" in results:
        curves = gimbal.fitted_curves(prior, recs["gimbal"], results["gimbal"])
        plots.gimbal_figure(os.path.join(directory, "gimbal.png"), prior, recs["gimbal"], curves,
                            results["gimbal"])
    if "flywheel" in results:
        model = flywheel.fitted_curve(prior, recs["flywheel"], results["flywheel"])
        plots.flywheel_figure(os.path.join(directory, "flywheel.png"), prior, recs["flywheel"], model,
                              results["flywheel"])
    if "body" in results:
        cart = results["body"].prior_cart
        curves = body.fitted_curves(cart, recs["body"], results["body"])
        plots.body_figure(os.path.join(directory, "body.png"), cart, curves, results["body"])


def summary(prior, results, out):
    from . import body, flywheel, gimbal
    rows = []
    for name, res in results.items():
        pri = {"gimbal": gimbal.gimbal_values, "flywheel": flywheel.wheel_values,
               "body": body.body_values}[name](prior)
        for k in res.names:
            v, s = res.values[k], res.sigma[k]
            rows.append("  %-8s %-8s %11.5g  +- %-9.2g (%5.2f %%)   prior %.5g%s" % (
                name, k, v, s, 100 * s / abs(v), pri[k],
                "" if mapping.determined(res, k) else "   not determined: prior kept"))
    return "identified (1 sigma):\n" + "\n".join(rows) + "\nwritten to %s" % out
