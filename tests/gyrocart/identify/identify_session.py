"""What a person does with `gyrocart identify` and `gyrocart design` at the simulated
cart, end to end (the design test and identify_plots.py; imported by name, as hilsim).

session(workdir, truth_text): the truth's cart file runs in `gyrocart sim bringup --pty
--hand`; `gyrocart identify` (both experiments, one session: the hand leaves the gimbal
free for [identify.gimbal] and holds it at its centre for [identify.flywheel], as the
prompts ask) from the prior a person has (randcart.prior_for: the shipped file with the
truth's measured R and N; and its operating speed wheel.Omega_rpm, the person's choice)
writes identified.toml (and, with plot_dir, the plots); then `gyrocart design --cart
identified.toml --push --json` against the same cart (with true_body, first the same with
identified-true-body.toml: the identified file with the truth's body values).  With body:
then, as docs/identify.md has the person do, the cart armed and let go under that design,
`gyrocart identify --experiment body --prior identified.toml` writes identified-body.toml,
and `gyrocart design --cart identified-body.toml --push` on the cart back on the stand.  Returns a dict: identify's and design's output, design's
JSON (None when it refused: its exit status and stderr are there), and the paths.
"""

import json
import os
import select
import subprocess
import sys
import time

import hilsim
import randcart

REPLY_TIMEOUT = "0.5"


def _gyrocart(port, *args, **kw):
    return [sys.executable, "-m", "gyrocart", "--port", port, "--timeout", REPLY_TIMEOUT] + list(args)


def identify_both(sim, workdir, prior, out, plot_dir=None, timeout=400):
    """Both experiments in one `identify`, the hand doing what each prompt asks; (returncode,
    stdout, stderr)."""
    fifo = os.path.join(workdir, "answers")
    if not os.path.exists(fifo):
        os.mkfifo(fifo)
    wfd = os.open(fifo, os.O_RDWR)          # open now: identify's open for reading never waits
    errf = open(os.path.join(workdir, "identify.err"), "w+")
    cmd = _gyrocart(sim.port, "identify", "--prior", str(prior), "--out", str(out), "--answers", fifo,
                    "--recording", os.path.join(workdir, "recording.npz"))
    if plot_dir:
        cmd += ["--plot", str(plot_dir)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=errf, text=True, bufsize=1)
    out_text = ""
    end = time.monotonic() + timeout
    try:
        while True:
            r, _, _ = select.select([p.stdout], [], [], max(0.0, end - time.monotonic()))
            if not r:
                p.kill()
                raise AssertionError("identify did not finish in %d s:\n%s" % (timeout, out_text))
            line = p.stdout.readline()
            if not line:
                break
            out_text += line
            if line.startswith("[identify.gimbal]"):
                sim.hand("gimbal free")
                os.write(wfd, b"\n")
            elif line.startswith("[identify.flywheel]"):
                sim.hand("gimbal 0")
                os.write(wfd, b"\n")
        p.wait(timeout=60)
    finally:
        os.close(wfd)
        errf.seek(0)
        err = errf.read()
        errf.close()
    return p.returncode, out_text, err


def design_push(sim, identified, timeout=300):
    """`gyrocart design --cart identified --push --json`: (returncode, JSON or None, stdout, stderr)."""
    p = subprocess.run(_gyrocart(sim.port, "design", "--cart", str(identified), "--push", "--json"),
                       capture_output=True, text=True, timeout=timeout)
    try:
        res = json.loads(p.stdout) if p.stdout.strip() else None
    except ValueError:
        res = None
    return p.returncode, res, p.stdout, p.stderr


def with_body_of(text, truth_text):
    """The cart file `text` with the body's values (randcart.VARIED["body"]) of truth_text."""
    doc = randcart.tomllib.loads(truth_text)
    return randcart.set_values(text, {("body", k): doc["body"][k] for k in randcart.VARIED["body"]})


def bench_params(rpm):
    """The firmware's flywheel speeds for a cart whose operating speed is not the firmware's
    default (the person sets them, as model.wheelspeeds gives them: wheel_rpm the speed,
    wheel_arm 0.8 of it): {} when it is the default."""
    from gyrocart.hil.fwparams import load_table
    table = load_table(hilsim.ELF)
    if int(round(rpm)) == table["wheel_rpm"].default:
        return {}
    return {"wheel_rpm": int(round(rpm)), "wheel_arm": int(round(0.8 * rpm))}


def arm_and_release(sim, timeout=120):
    """`gyrocart arm` with the hand holding the cart upright and the gimbal at its centre, then
    the hand lets go (what docs/identify.md asks before the body experiment); the cart must be
    BALANCING 1.5 s later: (True, "") or (False, why)."""
    from gyrocart.device import Cart, names
    sim.hand("tilt 0")
    sim.hand("gimbal 0")
    r = subprocess.run(_gyrocart(sim.port, "arm"), capture_output=True, text=True, timeout=timeout)
    if r.returncode != 0:
        return False, "gyrocart arm: status %d: %s%s" % (r.returncode, r.stdout, r.stderr)
    sim.hand("gimbal free")
    sim.hand("release")
    with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
        with cart.stream(50) as s:
            xs = list(s.samples(ticks=1500))
    if xs[-1].state != names.BALANCING:
        return False, "not balancing 1.5 s after the release: %s" % names.state_name(xs[-1].state)
    return True, ""


def identify_body(sim, workdir, prior, out, plot_dir=None, timeout=300):
    """`gyrocart identify --experiment body` on the balancing cart: (returncode, stdout, stderr)."""
    answers = os.path.join(workdir, "answers-body")
    with open(answers, "w") as f:
        f.write("\n" * 4)                   # Enter at every prompt: the person is ready
    cmd = _gyrocart(sim.port, "identify", "--experiment", "body", "--prior", str(prior), "--out", str(out),
                    "--answers", answers)
    if plot_dir:
        cmd += ["--plot", str(plot_dir)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


def session(workdir, truth_text, plot_dir=None, design=True, true_body=False, body=False):
    workdir = str(workdir)
    truth = os.path.join(workdir, "truth.toml")
    with open(truth, "w") as f:
        f.write(truth_text)
    ptext, _ = randcart.prior_for(truth_text)
    # the flywheel's operating speed is the person's choice: the prior has the truth's
    speed = {("wheel", "Omega_rpm"): randcart.tomllib.loads(truth_text)["wheel"]["Omega_rpm"]}
    ptext = randcart.set_values(ptext, speed)
    prior = os.path.join(workdir, "prior.toml")
    with open(prior, "w") as f:
        f.write(ptext)
    identified = os.path.join(workdir, "identified.toml")
    params = bench_params(speed[("wheel", "Omega_rpm")])
    scn = hilsim.write_scenario(os.path.join(workdir, "bench.toml"), truth, params=params)
    sim = hilsim.Sim(scn, workdir, os.path.join(workdir, "eeprom.bin"))
    out = dict(truth=truth, prior=prior, prior_text=ptext, identified=identified, bench_params=params)
    try:
        sim.hand("tilt 0")
        rc, text, err = identify_both(sim, workdir, prior, identified, plot_dir)
        out.update(identify_rc=rc, identify_out=text, identify_err=err)
        if rc == 0 and design and true_body:
            # what a body experiment would add: the identified file with the truth's body
            tb = os.path.join(workdir, "identified-true-body.toml")
            with open(identified) as f, open(tb, "w") as g:
                g.write(with_body_of(f.read(), truth_text))
            rc_b, res_b, dout_b, derr_b = design_push(sim, tb)
            out.update(true_body=tb, design_tb_rc=rc_b, design_tb=res_b, design_tb_out=dout_b,
                       design_tb_err=derr_b)
        if rc == 0 and design:
            rc, res, dout, derr = design_push(sim, identified)
            out.update(design_rc=rc, design=res, design_out=dout, design_err=derr)
        if rc == 0 and design and body:
            # the body experiment needs the cart balancing: with the design just pushed (made
            # on the body of the prior), armed and let go; then the file it writes is designed
            # from again, with the cart back on the stand (a new run of the same bench)
            ok, why = arm_and_release(sim)
            out.update(body_armed=ok, body_arm_why=why)
            if ok:
                with_body = os.path.join(workdir, "identified-body.toml")
                rc_i, text_i, err_i = identify_body(sim, workdir, identified, with_body, plot_dir)
                out.update(body_rc=rc_i, body_out=text_i, body_err=err_i, identified_body=with_body)
                sim.stop()
                sim = None
                if rc_i == 0:
                    sim = hilsim.Sim(scn, workdir, os.path.join(workdir, "eeprom.bin"))
                    sim.hand("tilt 0")
                    sim.hand("gimbal 0")
                    rc_b, res_b, dout_b, derr_b = design_push(sim, with_body)
                    out.update(design_body_rc=rc_b, design_body=res_b, design_body_out=dout_b,
                               design_body_err=derr_b)
    finally:
        if sim is not None:
            sim.stop()
    return out
