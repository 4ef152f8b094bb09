"""`gyrocart identify` against the simulated firmware with sensor noise and encoder
offsets: each experiment on the shipped cart and two of the random carts (randcart.py),
the HIL adding noise to every sensor the firmware reads and the cart file putting the
encoders' zeros off.  The same checks as the noise-free tests (test_identify_hil.py,
test_identify_hil_flywheel.py): each identified value within 5 % of the truth (friction
within 15 %) and within COVER of its reported sigmas.

The noise (the scenario's [noise], docs/sim.md "Sensor noise"), per seed of the HIL: every
edge of every sensor displaced by its own uniform draw (edge jitter: a sensor's edges are
not exactly where its lines are) -
- tilt and gimbal encoders: within +-0.4 count (+-36 electrical degrees of the 90 of a
  state: the upper end of the state-width errors motor-encoder data sheets give), so the
  count the firmware reads is the true count or one off, either way;
- tachometer: within +-0.1 of a pulse (+-36 electrical degrees: pulse-width error).
Also Gaussian position noise on the gimbal (the HIL's gimbal_counts), which chatters a
count at rest when the encoder stopped near an edge: identify takes a pulse whose records
before it stay within one count (identify.run.at_rest_before); when it took only still
ones, 0.5 counts of it left 2 of 16 pulses on random cart 1 and identify refused.
The offsets (the cart file the HIL runs): the gimbal encoder's zero 0.0037 rad off (as
the noise-free gimbal test), the tilt encoder's 0.5 deg (0.0087 rad: the cart is held at
the encoder's 10 counts, not at 0)."""

import os
import re

import pytest

import hilsim
import randcart
from gyrocart.device import Cart, names
from test_identify_hil import COVER, REPLY_TIMEOUT, TOL, identified, identify, truth_values
from test_identify_hil_flywheel import SPIN_PARAMS, WHEEL_TOL

NOISE = {"tilt_edge_counts": 0.4, "gimbal_edge_counts": 0.4, "tach_edge_pulses": 0.1}
OFFSETS = {("gimbal_encoder", "offset"): 0.0037, ("tilt_encoder", "offset"): 0.0087}
CARTS = [None, 1, 2]          # None: the shipped cart; else randcart.draw(seed)


@pytest.fixture(autouse=True)
def built():
    missing = [p for p in (hilsim.ELF, hilsim.HIL) if not os.path.exists(p)]
    if missing:
        pytest.fail("%s missing: run the tests through `make test`" % ", ".join(missing))


def truth_text(seed):
    text = randcart.shipped_text() if seed is None else randcart.draw(seed)[0]
    return randcart.set_values(text, OFFSETS)


def noisy_bench(tmp_path, text, gimbal, seed, noise=None):
    """The simulated cart held upright with NOISE on its sensors (the HIL's noise seed
    `seed`); the gimbal free or held at 0, as the prompts ask."""
    truth = tmp_path / "truth.toml"
    truth.write_text(text)
    scn = hilsim.write_scenario(str(tmp_path / "bench.toml"), str(truth), noise=noise or NOISE, seed=seed)
    sim = hilsim.Sim(scn, str(tmp_path), str(tmp_path / "eeprom.bin"))
    sim.hand("tilt 0")
    sim.hand("gimbal " + gimbal)
    return sim


def run_identify(tmp_path, text, experiment, gimbal, seed, noise=None):
    ptext, _ = randcart.prior_for(text)
    prior = tmp_path / "prior.toml"
    prior.write_text(ptext)
    sim = noisy_bench(tmp_path, text, gimbal, seed, noise)
    try:
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            before = cart.get(list(SPIN_PARAMS))
        p = identify(sim, tmp_path, prior, experiment=experiment)
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, out + err
        with Cart(sim.port, timeout=float(REPLY_TIMEOUT)) as cart:
            assert cart.status().state == names.INIT
            assert cart.get(list(SPIN_PARAMS)) == before
    finally:
        sim.stop()
    return ptext, out


def gimbal_misses(text, ptext, out_path):
    """The gimbal experiment's values off the truth (test_identify_hil's rule): a list of
    lines, empty when all are within TOL and COVER sigmas; omega_c may be 'not determined'."""
    got = identified(out_path)
    true, pri = truth_values(text), truth_values(ptext)
    k5_true = (true[("cage", "I_C22")] + true[("wheel", "I_G11")]
               + true[("gimbal_motor", "N")] ** 2 * true[("gimbal_motor", "J_m")])
    true[("cage", "I_C22")] = k5_true - (pri[("wheel", "I_G11")]
                                         + pri[("gimbal_motor", "N")] ** 2 * pri[("gimbal_motor", "J_m")])
    vague = {k for k in TOL if k not in {k for _, k in got}}
    bad = [] if vague <= {"omega_c"} else ["not identified: %s" % sorted(vague)]
    if "omega_c" in vague and not re.search(r"\nomega_c = [^\n]*not determined by identify",
                                            open(out_path).read()):
        bad.append("omega_c neither identified nor said to be not determined")
    for (sec, key), (v, s) in got.items():
        t = true[(sec, key)]
        tol = TOL[key] if key != "I_C22" else TOL[key] * k5_true / abs(t)     # 5 % of k5
        if abs(v - t) > tol * abs(t) or abs(v - t) > COVER * s:
            bad.append("%s.%s %.5g +- %.2g, true %.5g (%.2f %%, %.1f sigma)"
                       % (sec, key, v, s, t, 100 * (v - t) / t, (v - t) / s))
    return bad


def flywheel_misses(text, ptext, out_path):
    """The flywheel experiment's values off the truth (test_identify_hil_flywheel's rule)."""
    got = identified(out_path)
    true, pri = truth_values(text), truth_values(ptext)
    I_true = true[("wheel", "I_G33")] + true[("wheel_motor", "J_m")]
    true[("wheel", "I_G33")] = I_true - pri[("wheel_motor", "J_m")]
    bad = [] if {k for (s, k) in got if s in ("wheel", "wheel_motor")} == set(WHEEL_TOL) else \
        ["identified: %s" % sorted(got)]
    for (sec, key), (v, s) in got.items():
        if sec not in ("wheel", "wheel_motor"):
            continue
        t = true[(sec, key)]
        tol = WHEEL_TOL[key] if key != "I_G33" else WHEEL_TOL[key] * I_true / abs(t)
        if abs(v - t) > tol * abs(t) or abs(v - t) > COVER * s:
            bad.append("%s.%s %.5g +- %.2g, true %.5g (%.2f %%, %.1f sigma)"
                       % (sec, key, v, s, t, 100 * (v - t) / t, (v - t) / s))
    return bad


@pytest.mark.parametrize("seed", CARTS)
def test_gimbal_experiment_with_noise_and_offsets(tmp_path, seed):
    text = truth_text(seed)
    ptext, out = run_identify(tmp_path, text, "gimbal", "free", seed=11 if seed is None else seed)
    bad = gimbal_misses(text, ptext, tmp_path / "out.toml")
    assert not bad, "; ".join(bad) + "\n" + out


@pytest.mark.parametrize("seed", CARTS)
def test_flywheel_experiment_with_noise_and_offsets(tmp_path, seed):
    text = truth_text(seed)
    ptext, out = run_identify(tmp_path, text, "flywheel", "0", seed=11 if seed is None else seed)
    bad = flywheel_misses(text, ptext, tmp_path / "out.toml")
    assert not bad, "; ".join(bad) + "\n" + out


def test_gimbal_experiment_with_gaussian_position_noise(tmp_path):
    """Random cart 1 with 0.5 counts of Gaussian position noise on the gimbal encoder (and the
    offsets): enough pulses count as at rest for identify to go on (with only still records
    as rest it refused here), and the values are recovered as above."""
    text = truth_text(1)
    ptext, out = run_identify(tmp_path, text, "gimbal", "free", seed=1, noise={"gimbal_counts": 0.5})
    left_out = out.count("not at rest when it began")
    bad = gimbal_misses(text, ptext, tmp_path / "out.toml")
    print("pulses left out: %d of 16" % left_out)
    assert not bad, "; ".join(bad) + "\n" + out
