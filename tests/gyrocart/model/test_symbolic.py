"""Re-derive Lagrange's equations with sympy from the kinetic energies (7)-(11), (18)-(20)
and check the hand-written accelerations of gyrocart.model.dynamics at random states.

Coordinates phi, alpha and the wheel angle theta (theta-dot = Omega); psidot and sigma
are constants.  Prescribed Omega: the phi and alpha rows with theta-ddot given.  Dynamic
Omega: all three rows, the wheel's generalized force being the motor torque M_w.
"""

import math
import random

import numpy as np
import pytest
import sympy as sp

from cartdocs import random_cart
from gyrocart.model.dynamics import make_accel

P = sp.symbols("m_B I_B11 I_B22 I_B33 d1 m_C I_C11 I_C22 I_C33 m_G I_G11 I_G33 d2 "
               "m_L I_L11 I_L22 I_L33 x_l y_l z_l g psidot sigma F_d M_u M_w")
(m_B, I_B11, I_B22, I_B33, d1, m_C, I_C11, I_C22, I_C33, m_G, I_G11, I_G33, d2,
 m_L, I_L11, I_L22, I_L33, x_l, y_l, z_l, g, pd, sigma, F_d, M_u, M_w) = P
q = sp.symbols("phi alpha theta")
qd = sp.symbols("phid alphad Omega")
qdd = sp.symbols("phidd alphadd Omegad")


def energies(double):
    phi, alpha, _ = q
    phid, alphad, Om = qd
    s, c = sp.sin, sp.cos
    w1, w2, w3 = phid, pd * s(phi), pd * c(phi)
    w4 = phid * c(alpha) - pd * c(phi) * s(alpha)
    w5 = pd * s(phi) + alphad
    w6 = phid * s(alpha) + pd * c(phi) * c(alpha)
    v1, v2 = sigma + w2 * d1, w1 * d1
    v3, v4 = sigma + w2 * d2, w1 * d2
    v5 = sigma + w2 * z_l - w3 * y_l
    v6 = w3 * x_l - w1 * z_l
    v7 = w1 * y_l - w2 * x_l
    h = sp.Rational(1, 2)
    TB = h * m_B * (v1**2 + v2**2) + h * (w1**2 * I_B11 + w2**2 * I_B22 + w3**2 * I_B33)       # (7)
    TL = h * m_L * (v5**2 + v6**2 + v7**2) + h * (w1**2 * I_L11 + w2**2 * I_L22 + w3**2 * I_L33)  # (8)
    TC = h * m_C * (v3**2 + v4**2) + h * (w4**2 * I_C11 + w5**2 * I_C22 + w6**2 * I_C33)       # (9)
    # (10), axisymmetric wheel: I_G22 = I_G11
    TG = h * m_G * (v3**2 + v4**2) + h * (w4**2 * I_G11 + w5**2 * I_G11 + (w6 + Om)**2 * I_G33)
    if not double:
        return TB + TL + TC + TG                                                            # (11)
    w7 = phid * c(alpha) + pd * c(phi) * s(alpha)
    w8 = pd * s(phi) - alphad
    w9 = -phid * s(alpha) + pd * c(phi) * c(alpha)
    TC2 = h * (h * m_C * (v3**2 + v4**2) + h * (w7**2 * I_C11 + w8**2 * I_C22 + w9**2 * I_C33))  # (18)
    TG2 = h * (h * m_G * (v3**2 + v4**2)
               + h * (w7**2 * I_G11 + w8**2 * I_G11 + (w9 - Om)**2 * I_G33))               # (19)
    return TB + TL + (TC + TG) / 2 + TC2 + TG2                                             # (20)


def lagrange(double):
    """Return lambdified mass matrix M(q, qd, params) and vector F so that M qdd = F."""
    T = energies(double)
    phi = q[0]
    # gravity from heights of the mass centres (b3 = cos(phi) s3 - sin(phi) s2), g = g cos(gamma)
    V = g * (m_B * d1 * sp.cos(phi) + (m_C + m_G) * d2 * sp.cos(phi)
             + m_L * (z_l * sp.cos(phi) + y_l * sp.sin(phi)))
    # F_d at b toward -s2: the -s2 component of b's position is d1 sin(phi)
    Q = [F_d * sp.diff(d1 * sp.sin(phi), phi), M_u, M_w]
    M = sp.zeros(3, 3)
    F = sp.zeros(3, 1)
    for i in range(3):
        dT = sp.diff(T, qd[i])
        for j in range(3):
            M[i, j] = sp.diff(dT, qd[j])
        ddt_rest = sum(sp.diff(dT, q[j]) * qd[j] for j in range(3))
        F[i] = Q[i] - sp.diff(V, q[i]) + sp.diff(T, q[i]) - ddt_rest
    args = list(P) + list(q) + list(qd)
    return (sp.lambdify(args, M.tolist(), "math"), sp.lambdify(args, [F[i] for i in range(3)], "math"))


@pytest.fixture(scope="module", params=["single", "double"])
def derived(request):
    return request.param, lagrange(request.param == "double")


def _params(cart, Fd, Mu, Mw):
    return [cart.m_B, cart.I_B11, cart.I_B22, cart.I_B33, cart.d1, cart.m_C, cart.I_C11,
            cart.k["k5"] - cart.I_G11,   # I_C22 with the gimbal rotor's reflected inertia lumped in
            cart.I_C33, cart.m_G, cart.I_G11, cart.I_G33, cart.d2, cart.m_L, cart.I_L11,
            cart.I_L22, cart.I_L33, cart.x_l, cart.y_l, cart.z_l, cart.g, cart.psidot, cart.sigma,
            Fd, Mu, Mw]


def _close(a, b, scale):
    assert abs(a - b) <= 1e-9 * scale, (a, b)


def test_accelerations_match_lagrange(derived):
    conf, (Mf, Ff) = derived
    rng = random.Random(7)
    for seed in range(12):
        cart = random_cart(seed, configuration=conf, load=seed % 3 != 0, curve=seed % 4 != 0)
        acc = make_accel(cart)
        acc_dyn = make_accel(cart, dynamic_omega=True)
        for _ in range(5):
            x = [rng.uniform(-1.2, 1.2), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3), rng.uniform(-5, 5)]
            Om = rng.uniform(-600, 600)
            Fd, Mu, Mw, Omd = rng.uniform(-5, 5), rng.uniform(-1, 1), rng.uniform(-0.3, 0.3), rng.uniform(-300, 300)
            args = _params(cart, Fd, Mu, Mw) + [x[0], x[1], 0.0] + [x[2], x[3], Om]
            M = np.array(Mf(*args), dtype=float)
            F = np.array(Ff(*args), dtype=float).ravel()
            # prescribed Omega: rows phi, alpha with theta-ddot = Omd
            ref2 = np.linalg.solve(M[:2, :2], F[:2] - M[:2, 2] * Omd)
            got2 = acc(x[0], x[1], x[2], x[3], Om, Mu, Fd, Omd)
            # dynamic Omega: all three rows
            ref3 = np.linalg.solve(M, F)
            got3 = acc_dyn(x[0], x[1], x[2], x[3], Om, Mu, Fd, Mw)
            for ref, got in ((ref2, got2), (ref3, got3)):
                scale = max(1.0, float(np.max(np.abs(ref))))
                for r_, g_ in zip(ref, got):
                    _close(g_, r_, scale)


def test_x_l_cancels(derived):
    """docs/model.md: all x_l terms cancel; the model ignores x_l, the derivation must agree."""
    conf, (Mf, Ff) = derived
    cart = random_cart(3, configuration=conf)
    base = _params(cart, 1.0, 0.2, 0.1) + [0.3, -0.4, 0.0, 0.5, -0.7, 400.0]
    i = P.index(x_l)
    other = list(base)
    other[i] = base[i] + 0.37
    F1 = np.array(Ff(*base), dtype=float).ravel()
    F2 = np.array(Ff(*other), dtype=float).ravel()
    M1 = np.array(Mf(*base), dtype=float)
    M2 = np.array(Mf(*other), dtype=float)
    assert np.allclose(F1, F2, rtol=1e-12, atol=1e-12)
    assert np.allclose(M1, M2, rtol=1e-12, atol=1e-12)
