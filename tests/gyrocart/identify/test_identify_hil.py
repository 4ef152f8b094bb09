"""`gyrocart identify` against the simulated firmware, where the truth is known: the HIL
runs the cart file we give it (the shipped cart, and carts drawn at random within
+-50 % of it, friction included: randcart.py), every one with its gimbal encoder's zero
off (an offset).  identify starts from the prior a person would have (the shipped
file with the measured R and N) and must recover each identified value within 5 % of the
truth (friction within 15 %), with the truth inside four of its reported sigmas (COVER).

These runs have no sensor noise (the HIL's encoders, edges timed to the cycle, are exact
unless the scenario's [noise] says otherwise); with noise on the gimbal encoder, the tilt
encoder and the tachometer, and both encoders' zeros off: test_identify_hil_noise.py (and
on model data test_fit_model.py).  Also here: Ctrl-C in the middle of the experiment
leaves the cart in INIT with the gimbal braked and no capture running."""

import os
import re
import signal
import subprocess
import sys
import time

import pytest

import hilsim
import randcart
from gyrocart import exits
from gyrocart.device import Cart, names
from gyrocart.tomlfile import tomllib

TOL = {"I_C22": 0.05, "K_t": 0.05, "K_e": 0.05, "tau_c": 0.15, "omega_c": 0.15}
# within COVER sigmas: four, not the model-data tests' three, because each run here checks
# ~36 values on recordings that vary from run to run (requests on the wall clock): with
# honest sigmas one value in 370 lies beyond three by chance, one in 16 000 beyond four
COVER = 4.0
REPLY_TIMEOUT = "0.5"


@pytest.fixture(autouse=True)
def built():
    missing = [p for p in (hilsim.ELF, hilsim.HIL) if not os.path.exists(p)]
    if missing:
        pytest.fail("%s missing: run the tests through `make test`" % ", ".join(missing))


def bench(tmp_path, truth_text, gimbal="free"):
    """The simulated cart held upright; the gimbal free (the gimbal experiment) or held
    at 0 (the flywheel's), as the prompts ask."""
    truth = tmp_path / "truth.toml"
    truth.write_text(truth_text)
    scn = hilsim.write_scenario(str(tmp_path / "bench.toml"), str(truth))
    sim = hilsim.Sim(scn, str(tmp_path), str(tmp_path / "eeprom.bin"))
    sim.hand("tilt 0")
    sim.hand("gimbal " + gimbal)
    return sim


def identify(sim, tmp_path, prior_path, experiment="gimbal", extra=(), **kw):
    (tmp_path / "answers").write_text("\n" * 4)
    return subprocess.Popen(
        [sys.executable, "-m", "gyrocart", "--port", sim.port, "--timeout", REPLY_TIMEOUT, "identify",
         "--experiment", experiment, "--prior", str(prior_path), "--out", str(tmp_path / "out.toml"),
         "--answers", str(tmp_path / "answers")] + list(extra),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def identified(path):
    """{(section, key): (value, sigma)} of the lines identify fitted."""
    out, sec = {}, ""
    for line in open(path):
        m = re.match(r"^\s*\[(\w+)\]", line)
        if m:
            sec = m.group(1)
        m = re.match(r"^\s*(\w+)\s*=\s*([-+0-9.eE]+)\s*#\s*\+-\s*([0-9.eE+-]+) \(1 sigma", line)
        if m:
            out[(sec, m.group(1))] = (float(m.group(2)), float(m.group(3)))
    return out


def truth_values(text):
    doc = tomllib.loads(text)
    return {(s, k): float(v) for s, t in doc.items() if isinstance(t, dict) for k, v in t.items()
            if isinstance(v, (int, float))}


CARTS = [None, 1, 2, 3]       # None: the shipped cart; else randcart.draw(seed)


@pytest.mark.parametrize("seed", CARTS)
def test_gimbal_experiment_recovers_the_truth(tmp_path, seed):
    text = randcart.shipped_text() if seed is None else randcart.draw(seed)[0]
    text = randcart.set_values(text, {("gimbal_encoder", "offset"): 0.0037})
    ptext, _ = randcart.prior_for(text)
    prior = tmp_path / "prior.toml"
    prior.write_text(ptext)
    sim = bench(tmp_path, text)
    try:
        p = identify(sim, tmp_path, prior)
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, out + err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.status().state == names.INIT
    finally:
        sim.stop()
    got = identified(tmp_path / "out.toml")
    true = truth_values(text)
    # what the gimbal sees is k5: the file's I_C22 with the prior's I_G11 and J_m, N^2 J_m
    pri = truth_values(ptext)
    k5_true = (true[("cage", "I_C22")] + true[("wheel", "I_G11")]
               + true[("gimbal_motor", "N")] ** 2 * true[("gimbal_motor", "J_m")])
    k5_prior_rest = pri[("wheel", "I_G11")] + pri[("gimbal_motor", "N")] ** 2 * pri[("gimbal_motor", "J_m")]
    true[("cage", "I_C22")] = k5_true - k5_prior_rest
    # omega_c, the width of the smoothed Coulomb law, may come out too vague on some carts:
    # then the file must say so and keep the prior (mapping.MAX_REL); all else is identified
    vague = {k for k in TOL if k not in {k for _, k in got}}
    assert vague <= {"omega_c"}, got
    if vague:
        assert re.search(r"\nomega_c = [^\n]*not determined by identify \(the gimbal experiment gives "
                         r"it only to", (tmp_path / "out.toml").read_text())
    bad = []
    for (sec, key), (v, s) in got.items():
        t = true[(sec, key)]
        tol = TOL[key] if key != "I_C22" else TOL[key] * k5_true / abs(t)     # 5 % of k5
        if abs(v - t) > tol * abs(t) or abs(v - t) > COVER * s:
            bad.append("%s.%s %.5g +- %.2g, true %.5g (%.2f %%)" % (sec, key, v, s, t, 100 * (v - t) / t))
    assert not bad, "; ".join(bad) + "\n" + out


def test_ctrl_c_leaves_the_cart_idle(tmp_path):
    """Ctrl-C during the pulses: exit status 130, one line; the cart in INIT, the gimbal not
    driven (no pulse running: its command 0), no capture recording."""
    from gyrocart.protocol import messages as msg
    sim = bench(tmp_path, randcart.shipped_text())
    try:
        p = identify(sim, tmp_path, randcart.SCALED_CART, env=dict(os.environ, GYROCART_PROGRESS="1"))
        # wait for the third pulse to begin, then interrupt
        seen = ""
        end = time.monotonic() + 120
        while "pulse 3 of" not in seen and time.monotonic() < end:
            seen += p.stderr.readline()
        assert "pulse 3 of" in seen, seen
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        assert p.returncode == exits.INTERRUPTED, out + err
        assert [l for l in err.splitlines() if l.startswith("gyrocart: ") and "pulse" not in l] == \
            ["gyrocart: interrupted"], err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.status().state == names.INIT
            assert cart.capture_status().state != msg.CAPTURE_RUNNING
            with cart.stream(200) as s:
                xs = list(s.samples(ticks=300))
            assert xs and all(x.command == 0 for x in xs), [x.command for x in xs]
    finally:
        sim.stop()
    assert not (tmp_path / "out.toml").exists()
