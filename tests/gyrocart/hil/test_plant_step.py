"""The plant's fixed step is fine enough: 1 ms RK4 agrees with 1/8 ms to far below one count
(measured: at most 0.012 gimbal counts, 0.0005 tilt counts).

The fastest mode is the nutation (w_n = H / sqrt(J k5), about 41 rad/s for the scaled
cart): w_n dt = 0.04 at 1 ms.  Measured here on the paper's initial conditions with the
gimbal bridge shorted (what the firmware holds before arming) and with a constant drive,
in encoder counts of the cart file, over the first 0.4 s (the cart is falling by then).
"""

import math

import pytest

from gyrocart.hil.coupling import Encoders

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)


def trajectory(cart, substeps, duty):
    from gyrocart.model.plant import Plant
    p = Plant(cart, phi=math.radians(2), alpha=math.radians(25), substeps=substeps)
    out = []
    for _ in range(400):
        p.step(1e-3, duty, False, 0.3, False)
        out.append((p.tilt, p.alpha, p.theta))
    return out


@pytest.mark.parametrize("duty", [0.0, 0.2])
def test_one_ms_rk4_is_within_a_twentieth_of_a_count(plant_model, duty):
    from gyrocart.model.cart import load_cart
    cart = load_cart()
    enc = Encoders(cart)
    coarse, fine = trajectory(cart, 1, duty), trajectory(cart, 8, duty)
    err_tilt = max(abs(enc.tilt(a[0]) - enc.tilt(b[0])) for a, b in zip(coarse, fine))
    err_gim = max(abs(enc.gimbal(a[1]) - enc.gimbal(b[1])) for a, b in zip(coarse, fine))
    err_tach = max(abs(enc.tach(a[2]) - enc.tach(b[2])) for a, b in zip(coarse, fine))
    assert err_tilt < 0.05 and err_gim < 0.05 and err_tach < 0.05, (err_tilt, err_gim, err_tach)
    # and the motion is not trivial: many counts travelled
    assert abs(enc.gimbal(coarse[-1][1]) - enc.gimbal(coarse[0][1])) > 50
