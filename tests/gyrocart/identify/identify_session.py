"""What a person does with `gyrocart identify` and `gyrocart design` at the simulated
cart, end to end (the design test and identify_plots.py; imported by name, as hilsim).

session(workdir, truth_text): the truth's cart file runs in `gyrocart sim bringup --pty
--hand`; `gyrocart identify` (both experiments, one session: the hand leaves the gimbal
free for [identify.gimbal] and holds it at its centre for [identify.flywheel], as the
prompts ask) from the prior a person has (randcart.prior_for: the shipped file with the
truth's measured R and N; and its operating speed wheel.Omega_rpm, the person's choice)
writes identified.toml (and, with plot_dir, the plots); then `gyrocart design --cart
identified.toml --push --json` against the same cart (with true_body, first the same with
identified-true-body.toml: the identified file with the truth's body values, which
identify does not measure yet).  Returns a dict: identify's and design's output, design's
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


def session(workdir, truth_text, plot_dir=None, design=True, true_body=False):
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
    finally:
        sim.stop()
    return out
