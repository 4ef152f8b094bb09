import math

import numpy as np
import pytest

from gyrocart.model import linear as L
from gyrocart.model.cart import load_cart
from gyrocart.model.gains import Gains

G0 = Gains(-0.2, 0.1, 2.67)


@pytest.fixture(scope="module", params=["single", "double"])
def cart(request):
    return load_cart().with_(configuration=request.param)


def test_closed_form_matches_numerical_jacobian(cart):
    A, _, _ = L.state_matrices(cart, G0, psidot=0.0)
    Jn = L.numerical_jacobian(cart, G0, psidot=0.0, sigma=0.0)
    assert np.allclose(A, Jn, rtol=1e-6, atol=1e-6 * np.max(np.abs(A)))
    # with a turn: the exact Jacobian at x = 0 is the corrected (27) plus the psidot^2 terms
    for pd in (0.7, -1.3):
        A2, _, _ = L.state_matrices(cart, Gains(-0.2, 0.1, 2.67, 0.05), psidot=pd, order=2)
        Jn = L.numerical_jacobian(cart, Gains(-0.2, 0.1, 2.67, 0.05), psidot=pd, sigma=0.4)
        assert np.allclose(A2, Jn, rtol=1e-6, atol=1e-6 * np.max(np.abs(A2)))
        # and the first-order model differs from it exactly by the psidot^2 terms in a and c
        A1, _, _ = L.state_matrices(cart, G0, psidot=pd)
        A2b, _, _ = L.state_matrices(cart, G0, psidot=pd, order=2)
        k = cart.k
        diff = np.zeros((4, 4))
        diff[2, 0] = pd * pd * (k["k8"] + k["k2"] - k["k3"] + k["k5"] - k["k6"]) / k["J"]
        diff[3, 1] = pd * pd * k["k10"] / k["k5"]
        assert np.allclose(A2b - A1, diff, rtol=1e-12, atol=1e-12)


def test_uncorrected_paper_entries_are_wrong_in_a_turn():
    """Correction 4 (docs/model.md): b and d carry H_eff = H - psidot kappa; with plain H the Jacobian disagrees."""
    cart = load_cart()
    pd = 1.0
    Jn = L.numerical_jacobian(cart, G0, psidot=pd, sigma=0.0)
    H = cart.H
    assert Jn[2, 3] == pytest.approx(-(H - pd * cart.k["kappa"]) / cart.k["J"], rel=1e-6)
    assert abs(Jn[2, 3] - (-H / cart.k["J"])) > 1e-3 * abs(Jn[2, 3])


def test_char_poly_and_hurwitz_agree_with_eigenvalues(cart):
    rng = np.random.default_rng(0)
    n = 3000
    Ka, Ca, Kp = -rng.uniform(-0.5, 2, n), rng.uniform(-0.05, 0.5, n), rng.uniform(-1, 12, n)
    pd = rng.uniform(-1.5, 1.5, n)
    ent = L.entries(cart, Ka, Ca, Kp, 0.0, pd)
    co = np.array(L.char_coeffs(*ent))
    st, _ = L.hurwitz(*co)
    P = L.poles_many(cart, Ka, Ca, Kp, 0.0, pd)
    maxre = P.real.max(axis=1)
    clear = np.abs(maxre) > 1e-6
    assert np.all(st[clear] == (maxre[clear] < 0))
    assert st.sum() > 100 and (~st).sum() > 100
    for i in range(20):   # coefficients equal np.poly of A
        A, _, _ = L.state_matrices(cart, Gains(Ka[i], Ca[i], Kp[i]), psidot=pd[i])
        assert np.allclose(np.poly(A)[1:], co[:, i], rtol=1e-9, atol=1e-9)


def test_kphi_window():
    cart = load_cart()
    k5, J, H, G = cart.k["k5"], cart.k["J"], cart.H, cart.k["k7"] * cart.g
    Ka, Ca = -0.2, 0.1
    lo, hi = L.kphi_window(cart, Ka, Ca)
    B = H * H + J * Ka + k5 * G                      # the window's closed form (docs/model.md) at psidot = 0
    r = math.sqrt(B * B - 4 * H * H * k5 * G)
    assert lo == pytest.approx(Ca * (B - r) / (2 * H * k5), rel=1e-9)
    assert hi == pytest.approx(Ca * (B + r) / (2 * H * k5), rel=1e-9)
    assert lo > Ca * G / H                           # the printed bound (32) lies below the window
    kp = np.linspace(0.5 * lo, 1.5 * hi, 4001)
    st = L.is_stable(cart, Ka, Ca, kp)
    assert np.all(st == ((kp > lo) & (kp < hi)))
    # vectorized, with turn rate: the window edges are where the exact test flips
    Kas = np.array([-0.1, -0.3, -0.6]); pd = 0.3
    los, his = L.kphi_window(cart, Kas, 0.08, psidot=pd)
    for a, l_, h_ in zip(Kas, los, his):
        assert L.is_stable(cart, a, 0.08, l_ * 1.001, psidot=pd) and not L.is_stable(cart, a, 0.08, l_ * 0.999, psidot=pd)
        assert L.is_stable(cart, a, 0.08, h_ * 0.999, psidot=pd) and not L.is_stable(cart, a, 0.08, h_ * 1.001, psidot=pd)
    assert all(math.isnan(v) for v in L.kphi_window(cart, 0.5, 0.1))     # K_alpha > 0: none


def test_paper_conditions_pass_but_unstable_exists():
    cart = load_cart()
    rng = np.random.default_rng(3)
    n = 20000
    Ka, Ca, Kp = -rng.uniform(0, 2, n), rng.uniform(0, 0.5, n), rng.uniform(0, 30, n)
    H, G, J, k5 = cart.H, cart.k["k7"] * cart.g, cart.k["J"], cart.k["k5"]
    printed = (Ca > 0) & (Ka > (k5 * G - H * H) / J) & (Ka < 0) & (Kp > Ca * G / H)
    st = L.is_stable(cart, Ka, Ca, Kp)
    assert np.sum(printed & ~st) > 0.3 * np.sum(printed)    # many pass (29)-(32) and are unstable
    assert not np.any(st & ~printed)                         # the printed conditions are necessary
    i = np.nonzero(printed & ~st)[0][0]
    conds = L.paper_conditions(cart, Gains(Ka[i], Ca[i], Kp[i]))
    assert all(c["holds"] for c in conds) and [c["eq"] for c in conds] == ["(29)", "(30)", "(31)", "(32)"]
    assert np.max(L.poles(cart, Gains(Ka[i], Ca[i], Kp[i])).real) > 0


def test_equilibria():
    cart = load_cart()
    G = Gains(-0.3, 0.1, 2.67)
    for pd, sg in ((0.1, 0.2), (-0.2, 0.3)):
        p, a = L.equilibrium_paper(cart, G, pd, sg)
        pn, an = L.equilibrium_nonlinear(cart, G, pd, sg)
        assert p == pytest.approx(-pd * sg * cart.k["k7"] / (cart.k["k7"] * cart.g - pd * cart.H))
        assert a == pytest.approx(p * G.K_phi / (G.K_alpha + pd * cart.H))
        assert abs(pn - p) < 0.05 * abs(p) and abs(an - a) < 0.05 * abs(a)
    d = cart.with_(configuration="double")
    p, a = L.equilibrium_paper(d, G, 0.1, 0.2)
    assert p == pytest.approx(-0.02 / cart.g) and a == pytest.approx(p * G.K_phi / G.K_alpha)
    pn, an = L.equilibrium_nonlinear(d, G, 0.1, 0.2)
    assert abs(pn - p) < 0.02 * abs(p) and abs(an - a) < 0.05 * abs(a)


def test_critical_turn_rate():
    cart = load_cart()
    crit, neg = L.critical_turn_rate(cart, G0)
    assert 0 < crit <= min(-G0.K_alpha, cart.k["k7"] * cart.g) / cart.H + 1e-9   # within (31)
    assert np.max(L.poles(cart, G0, psidot=0.99 * crit).real) < 0
    assert np.max(L.poles(cart, G0, psidot=1.01 * crit).real) > 0
    assert neg < 0
    d = cart.with_(configuration="double")
    assert L.critical_turn_rate(d, G0) == (None, None)


def test_vectorized_shapes():
    cart = load_cart()
    Ka = np.full((10, 100), -0.2)
    st = L.is_stable(cart, Ka, 0.1, np.linspace(0, 30, 100))
    assert st.shape == (10, 100)
    assert L.poles_many(cart, Ka[:2], 0.1, 2.67).shape == (2, 100, 4)


def test_analyze_report_is_json_ready():
    import json
    an = L.analyze(load_cart(), G0)
    s = json.dumps(an, allow_nan=False)
    assert an["stable"] and an["kphi_window"][0] < 2.67 < an["kphi_window"][1]
    assert len(an["poles"]) == 4 and len(an["paper_conditions"]) == 4
    assert "critical_turn_rate" in json.loads(s)


def test_stopped_wheel_is_reported_not_crashing():
    cart = load_cart().with_(Omega=0.0)
    an = L.analyze(cart, G0)
    assert not an["stable"] and an["kphi_window"] is None and an["notes"]
