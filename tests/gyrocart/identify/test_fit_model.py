"""The fits on recordings made from the model with a known truth (synth.py): the shipped
cart and random carts within +-50 % (randcart.py), with encoder noise and an encoder
offset.  Each identified value within 5 % of the truth (friction within 15 %), and within
three of its reported sigmas of it (the uncertainty covers the truth).  The prior the fit
starts from is the shipped file with only the measured values (R, N) of the truth."""

import pytest

import randcart
import synth
from gyrocart.identify import flywheel, gimbal

TOL = {"k5": 0.05, "K_t": 0.05, "tau_c": 0.15, "omega_c": 0.15, "I_G33": 0.05, "b_m": 0.15}
COVER = 3.0
CARTS = [None, 11, 12]          # None: the shipped cart


def truth_and_prior(seed):
    text, truth = randcart.draw(seed) if seed is not None else (randcart.shipped_text(), None)
    ptext, prior = randcart.prior_for(text)
    if truth is None:
        truth = prior
    return truth, prior


def check(result, true_values):
    bad = []
    for k in result.names:
        v, s, t = result.values[k], result.sigma[k], true_values[k]
        err = abs(v - t) / abs(t)
        if err > TOL[k] or abs(v - t) > COVER * s:
            bad.append("%s: %.5g +- %.2g, true %.5g (%.2f %%)" % (k, v, s, t, 100 * err))
    assert not bad, "; ".join(bad)


@pytest.mark.parametrize("seed", CARTS)
def test_gimbal_recovers_its_combinations(seed):
    truth, prior = truth_and_prior(seed)
    truth = truth.with_(gimbal_offset=0.0123)          # the encoder's zero somewhere
    segs = synth.gimbal_segments(truth, noise_counts=0.4, seed=1)
    r = gimbal.fit_gimbal(prior, segs)
    check(r, gimbal.gimbal_values(truth))
    assert 0.2 < r.rms < 0.8, r.rms                       # quantization plus the noise, in counts


@pytest.mark.parametrize("seed", CARTS)
def test_flywheel_recovers_its_combinations(seed):
    truth, prior = truth_and_prior(seed)
    rec = synth.flywheel_recording(truth, noise_counts=0.3, seed=2, offset_counts=-1234)
    r = flywheel.fit_flywheel(prior, rec)
    check(r, flywheel.wheel_values(truth))


BODY_TOL = 0.05


@pytest.mark.parametrize("seed", CARTS)
def test_body_recovers_J_and_k7g(seed):
    """The body experiment on model data (synth_body.py: the Plant balancing under an LQR
    law, m2 steps, the wheel in a speed loop, noise on both encoders): J and k7 g within
    5 % and three sigmas; the prior holds the truth's gimbal and wheel values (what the
    other two experiments give) and the shipped body."""
    import synth_body
    from gyrocart.identify import body
    from gyrocart.model.cart import load_cart
    truth, _ = truth_and_prior(seed)
    ship = load_cart()
    prior = truth.with_(I_B11=ship.I_B11, d1=ship.d1, m_B=ship.m_B)
    segs = synth_body.body_segments(truth, noise_counts=0.3, seed=5)
    r = body.fit_body(prior, segs)
    tv = body.body_values(truth)
    bad = ["%s: %.5g +- %.2g, true %.5g (%.2f %%)" % (k, r.values[k], r.sigma[k], tv[k],
                                                     100 * (r.values[k] - tv[k]) / tv[k])
           for k in r.names if abs(r.values[k] - tv[k]) > min(BODY_TOL * tv[k], COVER * r.sigma[k])]
    assert not bad, "; ".join(bad)
    assert 0.3 < r.rms < 0.6, r.rms          # quantization and the noise, in counts
