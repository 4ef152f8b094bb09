"""Conventions and the inclined track, on the nonlinear right-hand side."""

import math

import pytest

from cartdocs import scaled_doc
from gyrocart.model.cart import load_cart, parse_cart
from gyrocart.model.dynamics import make_rhs, rk4_step, simulate
from gyrocart.model.gains import Gains


def test_sign_conventions():
    cart = load_cart()
    f = make_rhs(cart, Gains(0.0, 0.0, 0.0), F_d=1.0, Omega=0.0)
    assert f(0.0, [0.0, 0.0, 0.0, 0.0])[2] > 0        # F_d > 0 pushes toward positive phi
    f = make_rhs(cart, Gains(0.0, 0.0, 0.0), Omega=0.0)
    assert f(0.0, [0.1, 0.0, 0.0, 0.0])[2] > 0        # positive phi falls further (k7 > 0)
    # a left turn (psidot > 0) at speed leans the cart into the turn: phi_n < 0
    f = make_rhs(cart, Gains(0.0, 0.0, 0.0), psidot=0.5, sigma=1.0, Omega=0.0)
    assert f(0.0, [0.0, 0.0, 0.0, 0.0])[2] > 0        # the turn pushes the upright cart outward (+phi)


def test_incline_scales_gravity():
    d = scaled_doc()
    d["track"]["gamma"] = 0.3
    tilted = parse_cart(d, "tilted")
    flat = load_cart().with_(g=9.81 * math.cos(0.3))
    x = [0.05, 0.2, 0.1, -0.3]
    G = Gains(-0.2, 0.1, 2.67)
    assert make_rhs(tilted, G)(0.0, x) == pytest.approx(make_rhs(flat, G)(0.0, x), rel=1e-14)


def test_time_varying_disturbance_and_rk4():
    cart = load_cart()
    G = Gains(-0.2, 0.1, 2.67)
    pulse = lambda t: 2.0 if t < 0.1 else 0.0
    t, X, fell = simulate(cart, G, [0, 0, 0, 0], 3.0, dt=0.01, F_d=pulse)
    assert fell is None and max(X[:, 0]) > math.radians(0.05) and abs(X[-1, 0]) < math.radians(0.01)
    t2, X2, _ = simulate(cart, G, [0.03, 0.4, 0, 0], 1.0, dt=1e-3, method="rk4")
    _, X3, _ = simulate(cart, G, [0.03, 0.4, 0, 0], 1.0, dt=1e-3)
    assert abs(X2[-1] - X3[-1]).max() < 1e-6
