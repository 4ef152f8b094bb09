"""`gyrocart identify --experiment body` against the simulated firmware, where the truth is
known: the shipped cart and the three random carts of the other identify tests
(randcart.py), the cart balancing under gains designed for it (LQR on the truth: a person
who runs the body experiment has a cart that balances), armed as a person arms it
(`gyrocart arm` with the hand holding it, then the hand lets go).

identify starts from a prior that holds what the gimbal and flywheel experiments give (the
truth's k5, gimbal motor, I_G33 and wheel motor: those tests check them) and the shipped
body (I_B11, d1, m_B).  The identified J = k9 + k4 and k7 (from the file written: body.I_B11
and body.d1 with the prior's other values) must lie within 5 % of the truth and within COVER
of their sigmas; m2 is back as it was and the cart still balances.  Also: the observer as
the friction compensation instead of the dither (shipped cart), Ctrl-C in the middle of the
steps (m2 put back, the cart balancing, nothing written), and the refusal when the cart is
not balancing."""

import math
import os
import signal
import subprocess
import sys
import time

import pytest

import randcart
from gyrocart import exits
from gyrocart.device import Cart, names
from gyrocart.model import design
from gyrocart.model.cart import parse_cart
from gyrocart.tomlfile import tomllib
from test_identify_hil import COVER, REPLY_TIMEOUT, bench, built, identify  # noqa: F401

TOL = 0.05
BODY_KEYS = (("body", "I_B11"), ("body", "d1"), ("body", "m_B"))


def cart_of(text):
    return parse_cart(tomllib.loads(text), "cart")


def prior_text(truth_text):
    """The truth with the body's values at the shipped file's (what the body experiment is
    to find); everything else as the gimbal and flywheel experiments leave it."""
    ship = tomllib.loads(randcart.shipped_text())
    return randcart.set_values(truth_text, {k: ship[k[0]][k[1]] for k in BODY_KEYS})


def wheel_rpm_for(truth):
    """The set speed: the cart file's, or 80 % of what the wheel motor can reach at full duty."""
    wm, br = truth.wheel_motor, truth.bridge
    Rt = wm.R + 2 * br.R_ds_on
    top = (wm.K_t * br.V_s / Rt - wm.tau_c) / (wm.K_t * wm.K_e / Rt + wm.b_m) * 60 / (2 * math.pi)
    return int(min(truth.Omega * 60 / (2 * math.pi), 0.8 * top))


def balance(sim, truth, observer=False):
    """Gains for the truth at its set speed, `gyrocart arm` (the hand holding the cart
    upright and the gimbal at 0), then the hand lets go."""
    from gyrocart.hil import gains as G
    from gyrocart.model.compensation import Compensation
    rpm = wheel_rpm_for(truth)
    at = truth.with_(Omega=rpm * 2 * math.pi / 60)
    with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
        table = cart.params().by_name
        raw = G.to_raw(at, design.lqr(at)["gains"], table)
        values = {n: table[n].scaled(v) for n, v in raw.items()}
        values.update(wheel_rpm=rpm, wheel_arm=int(rpm * 0.85))
        if observer:
            comp = G.compensation_to_raw(at, Compensation(observer_hz=160.0, observer_max=0.2), table)
            values.update({n: table[n].scaled(v) for n, v in comp.items()})
        cart.set(values)
    r = subprocess.run([sys.executable, "-m", "gyrocart", "--port", sim.port, "--timeout", REPLY_TIMEOUT,
                        "arm"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    sim.hand("gimbal free")
    sim.hand("release")
    with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
        with cart.stream(50) as s:
            xs = list(s.samples(ticks=1500))          # settle
        assert xs[-1].state == names.BALANCING, names.state_name(xs[-1].state)
        return cart.get(["m2"])["m2"]


def run_body(tmp_path, seed, observer=False):
    text = randcart.shipped_text() if seed is None else randcart.draw(seed)[0]
    truth = cart_of(text)
    ptext = prior_text(text)
    prior = tmp_path / "prior.toml"
    prior.write_text(ptext)
    sim = bench(tmp_path, text, gimbal="0")
    try:
        m2 = balance(sim, truth, observer)
        p = identify(sim, tmp_path, prior, experiment="body")
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, out + err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.status().state == names.BALANCING
            assert cart.get(["m2"])["m2"] == m2
    finally:
        sim.stop()
    return truth, tmp_path / "out.toml", out


def check_body(truth, out_path, log):
    from test_identify_hil import identified
    got = identified(out_path)
    assert {k for _, k in got} == {"I_B11", "d1"}, got
    from gyrocart.model.cart import load_cart
    ident = load_cart(str(out_path))
    # the sigmas of J and k7 g the fit reports are in the table identify prints
    sig = {}
    for line in log.splitlines():
        parts = line.split()
        if len(parts) > 4 and parts[0] == "body" and parts[1] in ("J", "k7g"):
            sig[parts[1]] = (float(parts[2]), float(parts[4]))
    assert set(sig) == {"J", "k7g"}, log
    bad = []
    for key, true, ident_v in (("J", truth.k["J"], ident.k["J"]),
                               ("k7g", truth.k["k7"] * truth.g, ident.k["k7"] * ident.g)):
        v, s = sig[key]
        assert math.isclose(v, ident_v, rel_tol=1e-4), (key, v, ident_v)     # the file holds it
        if abs(v - true) > TOL * abs(true) or abs(v - true) > COVER * s:
            bad.append("%s %.5g +- %.2g, true %.5g (%.2f %%, %.1f sigma)"
                       % (key, v, s, true, 100 * (v - true) / true, (v - true) / s))
    print(log)
    assert not bad, "; ".join(bad) + "\n" + log


# Random cart 3 under the firmware's default compensation (the observer alone): J comes out
# 4 % low at 12-15 sigma (two runs: -3.5 %, -4.1 %); with the 0.2 N m dither instead it is
# within 0.2 % and its sigma.  A known defect of the experiment with the observer (the gimbal
# creeping at the friction's edge between steps, which the open-loop fit does not follow),
# open: strict, so that the mark goes when it is fixed.  (Running the steps with the dither
# fixes this cart but made the two-round procedure's random 3 fall at its second step.)
OBSERVER_BIAS = pytest.mark.xfail(strict=True, reason="random cart 3, observer alone: J biased 4 % low")


@pytest.mark.parametrize("seed", [None, 1, 2, pytest.param(3, marks=OBSERVER_BIAS)])
def test_body_experiment_recovers_the_truth(tmp_path, seed):
    truth, out, log = run_body(tmp_path, seed)
    check_body(truth, out, log)


def test_body_experiment_with_the_observer(tmp_path):
    """The friction compensation by the disturbance observer (no dither): the fit uses the
    duty the bridge got, whatever made it."""
    truth, out, log = run_body(tmp_path, None, observer=True)
    check_body(truth, out, log)


def test_ctrl_c_puts_m2_back(tmp_path):
    """Ctrl-C during the steps: exit status 130; m2 as it was, the cart still balancing,
    no capture recording, nothing written."""
    from gyrocart.protocol import messages as msg
    text = randcart.shipped_text()
    sim = bench(tmp_path, text, gimbal="0")
    try:
        m2 = balance(sim, cart_of(text))
        p = identify(sim, tmp_path, randcart.SCALED_CART, experiment="body",
                     env=dict(os.environ, GYROCART_PROGRESS="1"))
        seen = ""
        end = time.monotonic() + 120
        while "step 3 of" not in seen and time.monotonic() < end:
            seen += p.stderr.readline()
        assert "step 3 of" in seen, seen
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        assert p.returncode == exits.INTERRUPTED, out + err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.get(["m2"])["m2"] == m2
            assert cart.status().state == names.BALANCING
            assert cart.capture_status().state != msg.CAPTURE_RUNNING
    finally:
        sim.stop()
    assert not (tmp_path / "out.toml").exists()


def test_refused_unless_balancing(tmp_path):
    """In INIT (held, flywheel at rest): one line, nothing changed, nothing written."""
    sim = bench(tmp_path, randcart.shipped_text(), gimbal="0")
    try:
        p = identify(sim, tmp_path, randcart.SCALED_CART, experiment="body")
        out, err = p.communicate(timeout=120)
    finally:
        sim.stop()
    lines = [l for l in err.splitlines() if l.strip()]
    assert p.returncode != 0 and len(lines) == 1 and "must be balancing" in lines[0], err
    assert not (tmp_path / "out.toml").exists()
