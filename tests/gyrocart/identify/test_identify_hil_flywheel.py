"""`gyrocart identify --experiment flywheel` against the simulated firmware, where the
truth is known: the shipped cart and the same three random carts as the gimbal's test
(test_identify_hil.py, whose helpers this uses).  The flywheel's spin-up through the
firmware's SPINUP and the coast-down after DISARM: each identified value within 5 % of
the truth (friction within 15 %) and COVER sigmas; the spin-up parameters identify changed
in RAM are put back and the cart is in INIT afterwards."""

import pytest

from gyrocart.device import Cart, names
import randcart
from test_identify_hil import (COVER, CARTS, REPLY_TIMEOUT, bench, built, identified, identify,  # noqa: F401
                               truth_values)

WHEEL_TOL = {"I_G33": 0.05, "K_t": 0.05, "K_e": 0.05, "b_m": 0.15, "tau_c": 0.15}
SPIN_PARAMS = ("wheel_ramp", "wheel_kp", "wheel_duty")


@pytest.mark.parametrize("seed", CARTS)
def test_flywheel_experiment_recovers_the_truth(tmp_path, seed):
    """... and puts back the spin-up parameters it changed (RAM), the cart in INIT."""
    text = randcart.shipped_text() if seed is None else randcart.draw(seed)[0]
    ptext, _ = randcart.prior_for(text)
    prior = tmp_path / "prior.toml"
    prior.write_text(ptext)
    sim = bench(tmp_path, text, gimbal="0")
    try:
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            before = cart.get(list(SPIN_PARAMS))
        p = identify(sim, tmp_path, prior, experiment="flywheel")
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, out + err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.status().state == names.INIT
            assert cart.get(list(SPIN_PARAMS)) == before
    finally:
        sim.stop()
    got = identified(tmp_path / "out.toml")
    true, pri = truth_values(text), truth_values(ptext)
    # the flywheel sees I_G33 + J_m: the file's I_G33 is that less the prior's J_m
    I_true = true[("wheel", "I_G33")] + true[("wheel_motor", "J_m")]
    true[("wheel", "I_G33")] = I_true - pri[("wheel_motor", "J_m")]
    assert {k for _, k in got} == set(WHEEL_TOL), got
    bad = []
    for (sec, key), (v, s) in got.items():
        t = true[(sec, key)]
        tol = WHEEL_TOL[key] if key != "I_G33" else WHEEL_TOL[key] * I_true / abs(t)
        if abs(v - t) > tol * abs(t) or abs(v - t) > COVER * s:
            bad.append("%s.%s %.5g +- %.2g, true %.5g (%.2f %%)" % (sec, key, v, s, t, 100 * (v - t) / t))
    assert not bad, "; ".join(bad) + "\n" + out


def test_ctrl_c_in_the_spin_up_puts_everything_back(tmp_path):
    """Ctrl-C while the flywheel is driven: exit status 130; the cart back in INIT (the
    flywheel coasting, not driven), the spin-up parameters as they were, no capture
    recording, nothing written."""
    import os
    import signal
    import time
    from gyrocart import exits
    from gyrocart.protocol import messages as msg
    sim = bench(tmp_path, randcart.shipped_text(), gimbal="0")
    try:
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            before = cart.get(list(SPIN_PARAMS))
        p = identify(sim, tmp_path, randcart.SCALED_CART, experiment="flywheel",
                     env=dict(os.environ, GYROCART_PROGRESS="1"))
        # interrupt once the flywheel is driven (identify says so), a little into it
        seen = ""
        end = time.monotonic() + 120
        while "flywheel driven" not in seen and time.monotonic() < end:
            seen += p.stderr.readline()
        assert "flywheel driven" in seen, seen
        time.sleep(0.1)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=60)
        assert p.returncode == exits.INTERRUPTED, out + err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.get(list(SPIN_PARAMS)) == before
            assert cart.status().state == names.INIT
            assert cart.capture_status().state != msg.CAPTURE_RUNNING
            with cart.stream(50) as s:
                xs = list(s.samples(ticks=500))
            assert all(x.state == names.INIT for x in xs)
            assert xs[-1].wheel_rpm < xs[0].wheel_rpm          # coasting down
    finally:
        sim.stop()
    assert not (tmp_path / "out.toml").exists()
