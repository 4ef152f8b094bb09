import math

import numpy as np
import pytest

from gyrocart.errors import UsageError
from gyrocart.model import design
from gyrocart.model import linear as L
from gyrocart.model.cart import load_cart
from gyrocart.model.gains import Gains


@pytest.fixture(scope="module")
def cart():
    return load_cart()


def _poles(res):
    return np.array([complex(r, i) for r, i in res["analysis"]["poles"]])


def test_place_four_gains_is_exact(cart):
    want = np.array([-60, -8, -6 + 3j, -6 - 3j])
    res = design.place(cart, want, use_phidot=True)
    got = _poles(res)
    assert np.allclose(np.sort_complex(got), np.sort_complex(want), rtol=1e-7)
    assert res["analysis"]["stable"] and res["gains"]["K_phidot"] != 0


def test_place_three_gains_matches_what_it_can(cart):
    # a pole set the three gains can reach exactly: the poles of a known stable gain set
    target = L.poles(cart, Gains(-0.3, 0.08, 3.0))
    res = design.place(cart, target)
    g = res["gains"]
    assert g["K_phidot"] == 0.0
    assert g["K_alpha"] == pytest.approx(-0.3, rel=1e-6) and g["C_alpha"] == pytest.approx(0.08, rel=1e-6)
    assert g["K_phi"] == pytest.approx(3.0, rel=1e-6)
    assert res["placed"] and res["placement_error"] < 1e-6


def test_place_three_gains_says_when_it_misses(cart):
    # three gains fix only three of the four coefficients: this set is out of reach
    want = [-20 + 25j, -20 - 25j, -15, -1]
    res = design.place(cart, want)
    assert not res["placed"] and res["placement_error"] > 0.1
    assert res["requested_poles"] == [[-20, 25], [-20, -25], [-15, 0], [-1, 0]]
    text = "\n".join(design.placement_lines(res))
    assert "requested poles: -20+25j" in text and "MISSED" in text and "--phidot-gain" in text
    # the same request with the fourth gain is placed, and says so by not saying MISSED
    full = design.place(cart, want, use_phidot=True)
    assert full["placed"] and "MISSED" not in "\n".join(design.placement_lines(full))


def test_lqr(cart):
    full = design.lqr(cart, use_phidot=True)
    three = design.lqr(cart)
    for r in (full, three):
        assert r["analysis"]["stable"]
    assert three["gains"]["K_phidot"] == 0.0
    assert three["gains"]["K_alpha"] < 0 and three["gains"]["C_alpha"] > 0
    # the 3-gain optimum costs no less than the unconstrained LQR optimum
    from scipy.linalg import solve_continuous_lyapunov
    Q, R, X0, _ = design._bryson(None)
    A0, Bu = L.open_loop(cart)

    def cost(g):
        K = np.array([[-g["K_phi"], g["K_alpha"], -g["K_phidot"], g["C_alpha"]]])
        P = solve_continuous_lyapunov((A0 - Bu @ K).T, -(Q + K.T @ R @ K))
        return np.trace(P @ X0)
    assert cost(full["gains"]) <= cost(three["gains"]) * (1 + 1e-9)
    assert three["cost"] == pytest.approx(cost(three["gains"]), rel=1e-6)


def test_unstable_never_proposed(cart, monkeypatch):
    with pytest.raises(UsageError):
        design.place(cart, [-1, 2, -3, -4])
    # force a bad fit: if the exact test rejects the result it must raise, not return
    monkeypatch.setattr(design, "is_stable", lambda *a, **k: np.bool_(False))
    with pytest.raises(UsageError, match="exact test rejects"):
        design.lqr(cart, dict(alpha=math.radians(30)))    # weights whose first start stabilizes
