"""Lagrange's equations derived with sympy from the kinetic energies (7)-(11), (18)-(20)
(gyrocart.model.symbolic) against the hand-written accelerations of gyrocart.model.dynamics
at random states.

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
from gyrocart.model.symbolic import PARAM_NAMES, symbols
from gyrocart.model.symbolic import lagrange as symbolic_lagrange

P = symbols()[0] + symbols()[1]        # the physical parameters, then F_d, M_u, M_w
x_l = P[PARAM_NAMES.index("x_l")]
q, qd = symbols()[2], symbols()[3]


def lagrange(double):
    """Return lambdified mass matrix M(q, qd, params) and vector F so that M qdd = F."""
    M, F = symbolic_lagrange(double)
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
