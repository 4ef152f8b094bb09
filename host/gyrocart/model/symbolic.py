"""Lagrange's equations of the cart, derived with sympy from the kinetic energies (7)-(11)
and (18)-(20) of the paper: the model's symbolic source.

    M, F = lagrange(double)       # M qdd = F, 3 x 3 and 3 x 1 sympy matrices

Coordinates q = (phi, alpha, theta), theta the wheel angle relative to the cage
(theta-dot = Omega); psidot and sigma are constants; the generalized forces are the
disturbance F_d at b (on phi), the gimbal torque M_u (on alpha) and the wheel motor torque
M_w (on theta).  PARAMS are the symbols of the physical parameters, in the order
tests and the C generator (codegen.py) pass them; INPUTS the three generalized-force
inputs.  Two users: tests/gyrocart/model/test_symbolic.py checks dynamics.py's hand-written
accelerations against it, and codegen.py prints it as C for the compiled plant step.

Conventions (docs/model.md): `I_C22` stands for the cage's I_C22 with the gimbal rotor's
reflected inertia N^2 J_m lumped in (k5 - I_G11), and `g` for g cos(gamma) (the incline).
The wheel is axisymmetric (I_G22 = I_G11).  sympy is imported on use: it is a test and
generation dependency, not a run-time one.
"""

PARAM_NAMES = ("m_B I_B11 I_B22 I_B33 d1 m_C I_C11 I_C22 I_C33 m_G I_G11 I_G33 d2 "
               "m_L I_L11 I_L22 I_L33 x_l y_l z_l g psidot sigma").split()
INPUT_NAMES = ("F_d", "M_u", "M_w")
Q_NAMES = ("phi", "alpha", "theta")
QD_NAMES = ("phid", "alphad", "Omega")


def symbols():
    """(params, inputs, q, qd): tuples of sympy symbols named as above."""
    import sympy as sp
    return (tuple(sp.symbols(PARAM_NAMES)), tuple(sp.symbols(INPUT_NAMES)),
            tuple(sp.symbols(Q_NAMES)), tuple(sp.symbols(QD_NAMES)))


def energies(double):
    """The kinetic energy T of the single (11) or double (20) gyro cart."""
    import sympy as sp
    P, _, q, qd = symbols()
    (m_B, I_B11, I_B22, I_B33, d1, m_C, I_C11, I_C22, I_C33, m_G, I_G11, I_G33, d2,
     m_L, I_L11, I_L22, I_L33, x_l, y_l, z_l, g, pd, sigma) = P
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
    """(M, F), sympy matrices with M qdd = F (Lagrange's equations, q = phi, alpha, theta)."""
    import sympy as sp
    P, (F_d, M_u, M_w), q, qd = symbols()
    d1, m_B, m_C, m_G, d2, m_L = P[4], P[0], P[5], P[9], P[12], P[13]
    y_l, z_l, g = P[18], P[19], P[20]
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
    return M, F


def param_values(cart, psidot=None, sigma=None):
    """The numbers of PARAMS for a cart (dict by name), psidot and sigma defaulting to its track."""
    v = {n: float(getattr(cart, n)) for n in PARAM_NAMES if n not in ("I_C22", "g", "psidot", "sigma")}
    import math
    v["I_C22"] = cart.k["k5"] - cart.I_G11     # the gimbal rotor's reflected inertia lumped in
    v["g"] = cart.g * math.cos(cart.gamma)
    v["psidot"] = float(cart.psidot if psidot is None else psidot)
    v["sigma"] = float(cart.sigma if sigma is None else sigma)
    return v
