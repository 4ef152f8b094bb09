"""The paper's claims (section 4, Figures 3-7), checked on the nonlinear model."""

import math

import numpy as np
import pytest

from gyrocart.model import linear as L
from gyrocart.model.cart import load_cart
from gyrocart.model.dynamics import simulate
from gyrocart.model.figures import figure_runs, plot_figure
from gyrocart.model.gains import Gains


@pytest.fixture(scope="module")
def figs():
    return figure_runs(load_cart())


def _final(run):
    X = run["X"]
    i = np.nonzero(np.isfinite(X[:, 0]))[0][-1]
    return np.degrees(X[i]), run["t"][i]


def _settled(run, tol_deg=0.05):
    x, t = _final(run)
    return run["fell"] is None and abs(x[0]) < tol_deg and abs(x[1]) < tol_deg


def test_initial_state_is_the_papers(figs):
    for fig in figs.values():
        for r in fig["runs"]:
            assert np.allclose(np.degrees(r["X"][0]), [2.0, 25.0, 0.0, 0.0])


def test_figure3_K_alpha(figs):
    pos, zero, neg = figs[3]["runs"]
    assert pos["gains"].K_alpha > 0 and pos["fell"] is not None        # diverges
    x, t = _final(zero)                                                 # alpha does not return
    assert zero["fell"] is None and t == pytest.approx(5.0)
    assert abs(x[0]) < 0.05 and abs(x[1]) > 10.0 and abs(x[3]) < 0.05
    assert neg["gains"].K_alpha < 0 and _settled(neg)                   # returns upright


def test_figure4_C_alpha(figs):
    pos, zero, neg = figs[4]["runs"]
    assert _settled(pos)
    assert zero["fell"] is not None and neg["fell"] is not None


def test_figure5_K_phi(figs):
    twice, equal, half = figs[5]["runs"]
    assert twice["gains"].K_phi == pytest.approx(2 * equal["gains"].K_phi)
    assert _settled(twice)
    assert equal["fell"] is not None and half["fell"] is not None
    # the exact test says so too: the printed bound lies below the stable window
    g = twice["gains"]
    lo, hi = L.kphi_window(figs[5]["cart"], g.K_alpha, g.C_alpha)
    assert equal["gains"].K_phi < lo < twice["gains"].K_phi < hi


def test_figures6_7_turn_rates(figs):
    slow, fast = figs[6]["runs"]
    crit = figs[6]["critical"]
    assert slow["psidot"] < crit < fast["psidot"]
    assert slow["fell"] is None and fast["fell"] is not None
    for r in figs[7]["runs"]:                     # the double gyro is stable at both
        assert r["fell"] is None
        x, _ = _final(r)
        pe, ae = L.equilibrium_nonlinear(figs[7]["cart"], r["gains"], r["psidot"], r["sigma"])
        assert abs(x[0] - math.degrees(pe)) < 0.05 and abs(x[1] - math.degrees(ae)) < 0.1 and abs(x[3]) < 0.1


def test_single_gyro_settles_to_its_equilibrium_in_a_slow_turn(figs):
    slow = figs[6]["runs"][0]
    x, _ = _final(slow)
    pe, ae = L.equilibrium_nonlinear(figs[6]["cart"], slow["gains"], slow["psidot"], slow["sigma"])
    assert abs(x[0] - math.degrees(pe)) < 0.05 and abs(x[1] - math.degrees(ae)) < 0.1


def test_critical_turn_rate_on_the_nonlinear_model():
    cart = load_cart()
    G = Gains(-0.2, 0.1, 2.67)
    crit, _ = L.critical_turn_rate(cart, G)
    x0 = [math.radians(0.5), math.radians(2.0), 0.0, 0.0]
    _, X, fell = simulate(cart, G, x0, 12.0, dt=0.01, psidot=0.85 * crit, sigma=0.1, rtol=1e-8)
    assert fell is None
    _, X, fell = simulate(cart, G, x0, 12.0, dt=0.01, psidot=1.15 * crit, sigma=0.1, rtol=1e-8)
    assert fell is not None


def test_printed_conditions_pass_yet_nonlinear_model_falls():
    cart = load_cart()
    rng = np.random.default_rng(5)
    n = 5000
    Ka, Ca, Kp = -rng.uniform(0, 1, n), rng.uniform(0.01, 0.3, n), rng.uniform(0, 30, n)
    H, G, J, k5 = cart.H, cart.k["k7"] * cart.g, cart.k["J"], cart.k["k5"]
    printed = (Ka > (k5 * G - H * H) / J) & (Kp > Ca * G / H)
    maxre = L.poles_many(cart, Ka, Ca, Kp).real.max(axis=1)
    i = int(np.argmax(np.where(printed, maxre, -np.inf)))
    g = Gains(Ka[i], Ca[i], Kp[i])
    assert all(c["holds"] for c in L.paper_conditions(cart, g)) and maxre[i] > 0.5
    assert not L.analyze(cart, g)["stable"]
    _, X, fell = simulate(cart, g, [math.radians(0.2), 0.0, 0.0, 0.0], 10.0, dt=0.01, rtol=1e-8)
    assert fell is not None


def test_figure_pngs(figs, tmp_path):
    for num, fig in figs.items():
        p = tmp_path / ("figure%d.png" % num)
        plot_figure(num, fig, str(p))
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10000
