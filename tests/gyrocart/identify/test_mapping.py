"""Fitted values into the cart file: moments that break a body's triangle inequality against
the unmeasured priors move those priors, and the file written still reads as a cart (its
values are rounded to 6 digits: the move must clear the inequality after rounding)."""

import pytest

from gyrocart.identify import cartfile, mapping
from gyrocart.identify.fitting import FitResult
from gyrocart.model.cart import SCALED_CART, load_cart, parse_cart
from gyrocart.tomlfile import tomllib


def result(values):
    return FitResult(tuple(values), dict(values), {k: 1e-3 * abs(v) for k, v in values.items()},
                     None, 0.3, 1000, 1.0)


@pytest.mark.parametrize("excess", [1.0 + 1e-7, 1.0 + 3e-7, 1.3])
def test_moved_moments_keep_the_file_a_cart(excess, tmp_path):
    prior = load_cart()
    # a wheel just heavier than twice its I_G11 allows, and a cage whose I_C22 exceeds
    # I_C11 + I_C33, by a hair and by a lot
    I = 2 * prior.I_G11 * excess + prior.wheel_motor.J_m
    k5 = (prior.I_C11 + prior.I_C33) * excess + I / 2 + prior.gimbal_motor.N ** 2 * prior.gimbal_motor.J_m
    fw = result({"I_G33": I, "K_t": 0.03, "b_m": 2e-6, "tau_c": 5e-3})
    gb = result({"k5": k5, "K_t": 0.03, "tau_c": 3e-3, "omega_c": 0.3})
    e, cart = mapping.entries_for(prior, gb, fw)
    text = cartfile.render(open(SCALED_CART).read(), e, ["test"])
    written = parse_cart(tomllib.loads(text), "out")          # raises if not a cart
    assert abs(written.k["k5"] - k5) <= 1e-5 * k5
    assert abs(written.I_G33 - I) <= 1e-5 * I
    assert "moved from" in text
    cartfile.write(str(tmp_path / "c.toml"), text)
