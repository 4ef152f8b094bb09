"""Gain design from a cart file and a requested behaviour, checked by the exact test.

Two ways to ask:
  place  closed-loop poles.  With the phidot gain all four poles are placed exactly
         (scipy.signal.place_poles).  With the paper's three gains only three of the four
         coefficients of (28) are free: a2 = (H_eff^2 - k5 G)/(J k5) + K'/k5 follows
         from the others.  The gains are fitted to all four coefficients in log scale by
         least squares and the poles actually obtained are reported.
  lqr    LQR weights (Bryson's rule: the largest acceptable phi, alpha, rates and M_u).
         With the phidot gain: scipy.linalg.solve_continuous_are.  Without it: the LQR
         cost trace(P X0) (X0 = diag of the squared maxima) is minimized over the three
         gains by Nelder-Mead, starting from the full LQR with the phidot gain removed.
Every result is passed through the exact test; an unstable one is never returned.
"""

import math

import numpy as np

from ..errors import InputFileError, UsageError
from .gains import Gains
from .linear import analyze, char_coeffs, entries, is_stable, open_loop


class NoDesign(UsageError):
    """The weights asked for have no stabilizing design (a user's error when they were asked
    for; a rung to leave out when design steps through several: designcheck.designable)."""

DEFAULT_MAX = dict(phi=math.radians(2.0), alpha=math.radians(10.0), phidot=math.radians(30.0),
                   alphadot=3.0, M_u=0.5)


def _checked(cart, G, psidot, how):
    if not bool(is_stable(cart, G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot, psidot)):
        raise UsageError("%s gave gains the exact test rejects (%s): ask for another behaviour" % (how, G.label()))
    return dict(method=how, gains=G.as_dict(), analysis=analyze(cart, G, psidot))


def _from_K(K):
    """u = -K x with x = (phi, alpha, phidot, alphadot) -> the paper's gains."""
    K = np.ravel(K)
    return Gains(K_alpha=float(K[1]), C_alpha=float(K[3]), K_phi=float(-K[0]), K_phidot=float(-K[2]))


def place(cart, poles, use_phidot=False, psidot=0.0):
    poles = np.asarray(poles, dtype=complex)
    if poles.shape != (4,):
        raise UsageError("give exactly four poles")
    if np.any(poles.real >= 0):
        raise UsageError("requested poles must have negative real parts")
    want = np.real(np.poly(poles))[1:]          # p3, p2, p1, p0
    if use_phidot:
        from scipy.signal import place_poles
        A0, Bu = open_loop(cart, psidot)
        try:
            res = place_poles(A0, Bu, poles)
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise UsageError("pole placement failed: %s" % exc) from None
        return _placed(_checked(cart, _from_K(res.gain_matrix), psidot, "place (4 gains)"), poles)
    from scipy.optimize import least_squares
    k5 = cart.k["k5"]
    a, b, c0, d, _, _ = [float(v) for v in entries(cart, 0.0, 0.0, 0.0, 0.0, psidot)]
    # start: match a3, a0, a1 exactly (c0 = -psidot H/k5 is c at K_alpha = 0)
    C = want[0] * k5
    Ka = -(want[3] / a - c0) * k5 if a else -1.0
    e = -C / k5
    Kp = k5 * (a * e - want[2]) / b

    def resid(z):
        ent = entries(cart, z[0], z[1], z[2], 0.0, psidot)
        got = np.array(char_coeffs(*ent), dtype=float)
        return np.log(np.abs(got) + 1e-300) - np.log(np.abs(want)) + 10.0 * (got <= 0)

    sol = least_squares(resid, [Ka, C, Kp], x_scale=np.abs([Ka, C, Kp]) + 1e-6)
    G = Gains(*[float(v) for v in sol.x])
    return _placed(_checked(cart, G, psidot, "place (3 gains, least squares on the coefficients of (28))"),
                   poles)


# a reached pole within this relative distance of its requested one counts as placed
PLACE_TOL = 1e-3


def _placed(out, poles):
    """Add the requested poles and how far the reached ones are from them.

    Three gains cannot place four poles in general, so the result must say where the
    poles went: each requested pole is paired with a reached one (the pairing that
    minimizes the total distance), and `placement_error` is the largest distance
    relative to the requested pole's magnitude."""
    from scipy.optimize import linear_sum_assignment
    reached = np.array([complex(re, im) for re, im in out["analysis"]["poles"]])
    cost = np.abs(poles[:, None] - reached[None, :])
    rows, cols = linear_sum_assignment(cost)
    rel = [float(cost[r, c] / max(abs(poles[r]), 1e-12)) for r, c in zip(rows, cols)]
    out["requested_poles"] = [[float(p.real), float(p.imag)] for p in poles]
    out["placement_error"] = max(rel)
    out["placed"] = max(rel) <= PLACE_TOL
    return out


def _bryson(maxima):
    m = dict(DEFAULT_MAX)
    m.update({k: v for k, v in (maxima or {}).items() if v is not None})
    bad = set(m) - set(DEFAULT_MAX)
    if bad:
        raise UsageError("unknown LQR weight(s): %s" % ", ".join(sorted(bad)))
    if any(v <= 0 for v in m.values()):
        raise UsageError("LQR maxima must be positive")
    x = np.array([m["phi"], m["alpha"], m["phidot"], m["alphadot"]])
    return np.diag(1.0 / x ** 2), np.array([[1.0 / m["M_u"] ** 2]]), np.diag(x ** 2), m


# When no start stabilizes the three-gain search (a slow flywheel, a high centre of mass),
# it is continued down in flywheel speed from this multiple of the cart's, in these steps.
CONTINUE_FROM = 2.0
CONTINUE_STEPS = 10


def lqr(cart, maxima=None, use_phidot=False, psidot=0.0, start=None, _continued=False):
    """LQR gains; `start` (a Gains, three-gain form only) is one more starting point for
    the output-feedback search - e.g. the design at a neighbouring flywheel speed, which
    is how the gain schedule (schedule.py) reaches speeds where the default starts fail.
    If no start works, the design is continued from a faster flywheel (CONTINUE_FROM x the
    cart's speed, where the gyroscope stabilizes easily) down to the cart's, each step
    starting from the one before."""
    from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov
    Q, R, X0, m = _bryson(maxima)
    A0, Bu = open_loop(cart, psidot)
    try:
        P = solve_continuous_are(A0, Bu, Q, R)
    except (ValueError, np.linalg.LinAlgError) as exc:
        # the plant is so badly scaled (a huge mass against a small flywheel, say)
        # that the Riccati equation has no finite solution
        raise InputFileError("%s: the LQR design has no solution for this cart (%s): check its "
                         "masses, lengths and flywheel" % (cart.source, str(exc).rstrip("."))) from None
    K = np.linalg.solve(R, Bu.T @ P)
    full = _from_K(K)
    if use_phidot:
        out = _checked(cart, full, psidot, "lqr (4 gains)")
        out["maxima"] = m
        return out
    from scipy.optimize import minimize

    def cost(z):
        Kz = np.array([[-z[2], z[0], 0.0, z[1]]])
        Acl = A0 - Bu @ Kz
        if np.max(np.linalg.eigvals(Acl).real) >= -1e-6:
            return 1e30
        Pz = solve_continuous_lyapunov(Acl.T, -(Q + Kz.T @ R @ Kz))
        return float(np.trace(Pz @ X0))

    starts = [[full.K_alpha, full.C_alpha, full.K_phi]]
    if start is not None:
        starts.append([start.K_alpha, start.C_alpha, start.K_phi])
    # a second start from the 4-gain poles fitted with three gains
    try:
        p = np.linalg.eigvals(A0 - Bu @ K)
        g3 = place(cart, p, False, psidot)["gains"]
        starts.append([g3["K_alpha"], g3["C_alpha"], g3["K_phi"]])
    except UsageError:
        pass
    best = None
    for z0 in starts:
        if cost(z0) >= 1e30:
            continue
        r = minimize(cost, z0, method="Nelder-Mead", options=dict(xatol=1e-8, fatol=1e-10, maxiter=4000))
        if best is None or r.fun < best.fun:
            best = r
    if (best is None or best.fun >= 1e30) and not _continued and start is None:
        G = None
        for f in np.linspace(CONTINUE_FROM, 1.0, CONTINUE_STEPS + 1)[:-1]:
            try:
                G = Gains(**lqr(cart.with_(Omega=cart.Omega * f), maxima, False, psidot, G, True)["gains"])
            except UsageError:
                G = None
                break
        if G is not None:
            return lqr(cart, maxima, False, psidot, G, True)
    if best is None or best.fun >= 1e30:
        raise NoDesign("no stabilizing three-gain LQR design found for these weights")
    out = _checked(cart, Gains(*[float(v) for v in best.x]), psidot, "lqr (3 gains, optimal output feedback)")
    out["maxima"] = m
    out["cost"] = best.fun
    return out


def _fmt(poles):
    return ", ".join("%.4g%+.4gj" % (re, im) for re, im in poles)


def placement_lines(res):
    """The text a person reads for a pole placement: both pole sets, and a miss said
    in words (the JSON output carries the same fields)."""
    if "requested_poles" not in res:
        return []
    lines = ["requested poles: " + _fmt(res["requested_poles"]),
             "reached poles:   " + _fmt(res["analysis"]["poles"])]
    if not res["placed"]:
        hint = "" if "4 gains" in res["method"] else (
            ": three gains cannot place four poles in general; --phidot-gain places all four")
        lines.append("MISSED: the reached poles are up to %.3g %% away from the requested ones%s"
                     % (100 * res["placement_error"], hint))
    return lines
