"""The paper's nonlinear equations of motion, eq (13)-(14) single gyro, (21)-(22) double gyro.

State: phi (roll), alpha (precession), phidot, alphadot; and the wheel speed Omega
relative to the cage, either prescribed (the paper: held by its motor, Omegadot given)
or dynamic (a third Lagrange coordinate driven by the wheel motor torque M_w).

The equations are solved for the accelerations in closed form with plain float math
(math.sin/cos, no numpy): at this size that is several times faster than arrays.  A
symbolic re-derivation in tests/gyrocart/model/test_symbolic.py checks every term.

Sign conventions (docs/model.md): phi > 0 tips b3 toward -s2 (to the right); psidot > 0 is a
left turn; F_d > 0 pushes toward -s2; Omega > 0 spins the wheel about +c3.
"""

import math

STATE = ("phi", "alpha", "phidot", "alphadot")


def make_accel(cart, psidot=None, sigma=None, dynamic_omega=False):
    """Return accel(phi, alpha, phid, alphad, Omega, M_u, F_d, w) for the cart's configuration.

    Prescribed Omega (dynamic_omega False): w = Omegadot, returns (phidd, alphadd).
    Dynamic Omega (True): w = M_w, the motor torque on the wheel(s) about c3 (the
    generalized force of the wheel angle), returns (phidd, alphadd, Omegadot).
    psidot and sigma default to the cart's track; the incline enters as g cos(gamma).
    """
    k = cart.k
    pd = float(cart.psidot if psidot is None else psidot)
    sig = float(cart.sigma if sigma is None else sigma)
    gc = cart.g * math.cos(cart.gamma)
    m_L, y_l, z_l = cart.m_L, cart.y_l, cart.z_l
    consts = dict(
        k4=k["k4"], k5=k["k5"], k6=k["k6"], k9=k["k9"], k10=k["k10"],
        IG=cart.I_G33, d1=cart.d1, pd=pd, pd2=pd * pd, k7g=k["k7"] * gc,
        # sigma*psidot terms: -sig*pd*((c z + s y) m_L + c k7)
        spz=sig * pd * (z_l * m_L + k["k7"]), spy=sig * pd * y_l * m_L,
        K8=k["k8"] + k["k2"] - k["k3"] + k["k5"],
        Lzy2=m_L * (z_l * z_l - y_l * y_l), Lzy=m_L * z_l * y_l,
        # m_L d_l g s(phi + phi_l) = Ls*s(phi) + Lc*c(phi)
        Ls=m_L * cart.d_l * gc * math.cos(cart.phi_l), Lc=m_L * cart.d_l * gc * math.sin(cart.phi_l),
    )
    if cart.double:
        return _double(dynamic_omega, **consts)
    return _single(dynamic_omega, **consts)


def _single(dynamic, k4, k5, k6, k9, k10, IG, d1, pd, pd2, k7g, spz, spy, K8, Lzy2, Lzy, Ls, Lc):
    sin, cos = math.sin, math.cos

    def common(phi, alpha, phid, alphad, Omega, M_u, F_d):
        sp = sin(phi); cp = cos(phi); sa = sin(alpha); ca = cos(alpha)
        sa2 = sa * sa; ca2 = ca * ca; sc = sa * ca; d2a = sa2 - ca2
        HO = Omega * IG
        M11 = k9 + ca2 * k4 + sa2 * k6
        rest = (-2.0 * phid * alphad * sc * k10
                + pd * alphad * cp * (d2a * k10 - k5)
                - (cp * spz + sp * spy)
                - pd2 * (cp * sp * (K8 - sa2 * k4 - ca2 * k6 + Lzy2) + (sp * sp - cp * cp) * Lzy)
                + (alphad * ca + pd * ca * sp) * HO)
        Q = k7g * sp + Ls * sp + Lc * cp + F_d * d1 * cp
        alphadd = (M_u - pd * phid * cp * k5
                   - (phid * phid * sc - pd2 * cp * cp * sc - pd * phid * cp * d2a) * k10
                   - HO * (pd * cp * sa - phid * ca)) / k5
        return sp, cp, sa, ca, sa2, M11, Q - rest, alphadd

    if not dynamic:
        def accel(phi, alpha, phid, alphad, Omega, M_u, F_d, Omegadot):
            sp, cp, sa, ca, sa2, M11, rhs, alphadd = common(phi, alpha, phid, alphad, Omega, M_u, F_d)
            return (rhs - IG * sa * Omegadot) / M11, alphadd
        return accel

    def accel_dyn(phi, alpha, phid, alphad, Omega, M_u, F_d, M_w):
        sp, cp, sa, ca, sa2, M11, rhs, alphadd = common(phi, alpha, phid, alphad, Omega, M_u, F_d)
        # omega6-dot without its phidd term: the wheel's absolute spin rate is omega6 + Omega
        w6 = phid * alphad * ca - pd * (phid * sp * ca + cp * sa * alphad)
        phidd = (rhs - sa * M_w + IG * sa * w6) / (M11 - IG * sa2)
        return phidd, alphadd, M_w / IG - phidd * sa - w6
    return accel_dyn


def _double(dynamic, k4, k5, k6, k9, k10, IG, d1, pd, pd2, k7g, spz, spy, K8, Lzy2, Lzy, Ls, Lc):
    sin, cos = math.sin, math.cos

    def common(phi, alpha, phid, alphad, Omega, M_u, F_d):
        sp = sin(phi); cp = cos(phi); sa = sin(alpha); ca = cos(alpha)
        sa2 = sa * sa; ca2 = ca * ca; sc = sa * ca
        HO = Omega * IG
        M11 = k9 + ca2 * k4 + sa2 * k6
        rest = (-2.0 * phid * alphad * sc * k10
                - (cp * spz + sp * spy)
                - pd2 * (cp * sp * (K8 - sa2 * k4 - ca2 * k6 + Lzy2) + (sp * sp - cp * cp) * Lzy)
                + alphad * ca * HO)
        Q = k7g * sp + Ls * sp + Lc * cp + F_d * d1 * cp
        alphadd = (M_u - (phid * phid - pd2 * cp * cp) * sc * k10 + phid * ca * HO) / k5
        return sa, ca, sa2, M11, Q - rest, alphadd

    if not dynamic:
        def accel(phi, alpha, phid, alphad, Omega, M_u, F_d, Omegadot):
            sa, ca, sa2, M11, rhs, alphadd = common(phi, alpha, phid, alphad, Omega, M_u, F_d)
            return (rhs - IG * sa * Omegadot) / M11, alphadd
        return accel

    def accel_dyn(phi, alpha, phid, alphad, Omega, M_u, F_d, M_w):
        sa, ca, sa2, M11, rhs, alphadd = common(phi, alpha, phid, alphad, Omega, M_u, F_d)
        w = phid * alphad * ca   # d/dt(phid sin alpha) without its phidd term
        phidd = (rhs - sa * M_w + IG * sa * w) / (M11 - IG * sa2)
        return phidd, alphadd, M_w / IG - phidd * sa - w
    return accel_dyn


def make_rhs(cart, gains=None, psidot=None, sigma=None, F_d=0.0, M_2=0.0, Omega=None, M_u=None):
    """Right-hand side f(t, x) for scipy.integrate.solve_ivp, x = (phi, alpha, phidot, alphadot).

    The gimbal torque is the paper's control law
        M_u = -K_alpha alpha - C_alpha alphadot + K_phi phi + K_phidot phidot + M_2
    with `gains` a Gains (or a dict of those names), unless `M_u(t, x)` is given.
    F_d is a number or a function of t (N).  Omega (rad/s) defaults to the cart's and
    is held constant (prescribed), as in the paper.
    """
    from .gains import as_gains
    accel = make_accel(cart, psidot, sigma)
    W = float(cart.Omega if Omega is None else Omega)
    Fd_fun = F_d if callable(F_d) else None
    Fd0 = 0.0 if Fd_fun else float(F_d)
    Mu_fun = M_u
    if Mu_fun is None:
        G = as_gains(gains)
        Ka, Ca, Kp, Kpd, M2 = G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot, float(M_2)

    def rhs(t, x):
        phi, alpha, phid, alphad = x[0], x[1], x[2], x[3]
        if Mu_fun is None:
            mu = -Ka * alpha - Ca * alphad + Kp * phi + Kpd * phid + M2
        else:
            mu = Mu_fun(t, x)
        fd = Fd_fun(t) if Fd_fun else Fd0
        phidd, alphadd = accel(phi, alpha, phid, alphad, W, mu, fd, 0.0)
        return [phid, alphad, phidd, alphadd]
    return rhs


def rk4_step(f, t, x, dt):
    """One classical Runge-Kutta step of f(t, x) -> list, with plain lists (no numpy)."""
    n = len(x)
    k1 = f(t, x)
    x2 = [x[i] + 0.5 * dt * k1[i] for i in range(n)]
    k2 = f(t + 0.5 * dt, x2)
    x3 = [x[i] + 0.5 * dt * k2[i] for i in range(n)]
    k3 = f(t + 0.5 * dt, x3)
    x4 = [x[i] + dt * k3[i] for i in range(n)]
    k4 = f(t + dt, x4)
    return [x[i] + dt / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(n)]


def simulate(cart, gains, x0, duration, dt=1e-3, psidot=None, sigma=None, F_d=0.0,
             method="RK45", rtol=1e-9, atol=1e-11, phi_limit=math.radians(60), alphadot_limit=200.0):
    """Integrate the nonlinear model from x0 (rad, rad/s) for `duration` s.

    Returns (t, X, fell): t sampled every dt, X with columns STATE.  If |phi| reaches
    phi_limit (the cart has fallen; the model has no ground contact) or |alphadot| reaches
    alphadot_limit (the gimbal runs away) the run stops, the remaining rows of X are nan,
    and fell is the time it stopped (else None).
    method is a solve_ivp method, or "rk4" for the fixed-step integrator at step dt.
    """
    import numpy as np
    from scipy.integrate import solve_ivp
    f = make_rhs(cart, gains, psidot, sigma, F_d)
    n = int(round(duration / dt))
    t = np.arange(n + 1) * dt
    X = np.full((n + 1, 4), np.nan)
    if method == "rk4":
        x = [float(v) for v in x0]
        X[0] = x
        for i in range(n):
            x = rk4_step(f, t[i], x, dt)
            if abs(x[0]) >= phi_limit or abs(x[3]) >= alphadot_limit:
                return t, X, float(t[i + 1])
            X[i + 1] = x
        return t, X, None

    def fall(tt, x):
        return min(phi_limit - abs(x[0]), alphadot_limit - abs(x[3]))
    fall.terminal = True
    sol = solve_ivp(f, (0.0, t[-1]), [float(v) for v in x0], method=method, t_eval=t,
                    rtol=rtol, atol=atol, events=fall)
    if sol.status == -1:
        raise RuntimeError("integration failed: %s" % sol.message)
    X[:sol.y.shape[1]] = sol.y.T
    fell = float(sol.t_events[0][0]) if len(sol.t_events[0]) else None
    return t, X, fell
