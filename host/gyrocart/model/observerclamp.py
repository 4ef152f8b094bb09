"""The friction limit cycle with the disturbance observer's limit |f^| <= L in the loop.

describing.loop() holds the observer as the linear filter it is below its limit; the
firmware clamps its estimate to +-L (obs_max), and where the friction needs more than L
the clamp decides the cycle.  So with the observer on the describing function has two
nonlinearities: the friction f(alphadot) (describing.py) and the clamp sat_L on the
observer's output y = f_hat, taken as sat_L(y) - y, a torque added where the law takes
f_hat (loop()'s B_obs).  The clamp is modelled as a limit on the output of the unclamped
filter; the firmware clamps the filter's state, which is the same while the observer's
time constant (0.6 ms at 160 Hz) is short against the cycle, and for a slow observer only
an approximation.

First harmonic: for a rate amplitude A, the loop with the friction's N(A) as a damping
and the clamp's N_L(|y|) as a gain on f_hat, |y| = A |v_y / v_alphadot| from the loop's
own rightmost eigenvector (found consistent by bisection on N_L); the cycles are where its
rightmost poles cross the imaginary axis as A grows, as in describing._first_harmonic.
Then the harmonic balance on both signals (the odd harmonics of alphadot and of y).  Below
the limit this is describing.py's analysis of the loop with the observer, unchanged.
"""

import dataclasses
import math

import numpy as np

from .describing import (A_MAX, A_MIN, A_POINTS, HB_HARMONICS, HB_LAMBDA_STEP, HB_STEP, HB_TOLERANCE,
                         HB_WIDEN, HB_WIDEN_STEPS, _basis, describing_function, effective_friction)

N_L_BISECTIONS = 30
CONTINUATION_HARMONICS = 24     # odd harmonics in the continuation (half the harmonic balance's: speed)
CONTINUATION_FIRST = 8.0        # the first step of the continuation in the limit: friction / 8
CONTINUATION_SMALLEST = 128.0   # the smallest: friction / 128 (then the cycle has ended)
CONTINUATION_MAXFEV = 40       # Newton's evaluations per step
CROSSING_BISECTIONS = 40


def saturation_df(amplitude, limit):
    """N_L(Y): the fundamental of sat_L(Y sin th) over Y (1 below the limit)."""
    Y = np.asarray(amplitude, dtype=float)
    if limit <= 0:
        return np.zeros_like(Y)
    r = np.clip(limit / np.where(Y > 0, Y, 1.0), 0.0, 1.0)
    out = 2.0 / math.pi * (np.arcsin(r) + r * np.sqrt(1.0 - r * r))
    return np.where(Y <= limit, 1.0, out)


def clamped_matrix(lp, k, n_l):
    """The loop's A with the extra damping k at the gimbal and the clamp's gain n_l on f_hat."""
    n = len(lp["B"])
    e3 = np.eye(n)[3]
    eF = np.eye(n)[lp["observer"]["row"]]
    return lp["A"] - k * np.outer(lp["B"], e3) + (n_l - 1.0) * np.outer(lp["B_obs"], eF)


def _rightmost(A):
    ev, V = np.linalg.eig(A)
    i = int(np.argmax(ev.real))
    return float(ev[i].real), ev[i], V[:, i]


def critical(lp, k, amplitude):
    """(largest real part, eigenvalue, eigenvector, n_l) for the rate amplitude `amplitude`:
    the loop with damping k and the clamp's gain n_l consistent with the f_hat amplitude its
    own rightmost mode gives (|y| = amplitude |v_y/v_alphadot|)."""
    L = lp["observer"]["limit"]
    F = lp["observer"]["row"]

    def at(n_l):
        re, ev, vec = _rightmost(clamped_matrix(lp, k, n_l))
        y = amplitude * abs(vec[F]) / max(abs(vec[3]), 1e-300)
        return re, ev, vec, float(saturation_df(y, L))

    if L <= 0:
        return at(0.0)[:3] + (0.0,)
    re, ev, vec, nl = at(1.0)
    if nl >= 1.0:
        return re, ev, vec, 1.0
    lo, hi = 0.0, 1.0                      # h(lo) = N_L - n_l >= 0 at n_l = 0, < 0 at 1
    for _ in range(N_L_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if at(mid)[3] - mid > 0:
            lo = mid
        else:
            hi = mid
    n_l = 0.5 * (lo + hi)
    re, ev, vec, _ = at(n_l)
    return re, ev, vec, n_l


def first_harmonic(lp, f):
    """(cycles, lam, N): as describing._first_harmonic(full=True), with the clamp."""
    amps = np.geomspace(A_MIN, A_MAX, A_POINTS)
    N = describing_function(f, amps)
    lam = np.array([critical(lp, k, a)[0] for k, a in zip(N, amps)])
    F = lp["observer"]["row"]
    cycles = []
    for i in np.nonzero(np.sign(lam[:-1]) != np.sign(lam[1:]))[0]:
        lo, hi = math.log(amps[i]), math.log(amps[i + 1])
        s_lo = lam[i]
        for _ in range(CROSSING_BISECTIONS):
            mid = 0.5 * (lo + hi)
            Am = math.exp(mid)
            v = critical(lp, float(describing_function(f, [Am])[0]), Am)[0]
            if (v > 0) == (s_lo > 0):
                lo = mid
            else:
                hi = mid
        Aa = math.exp(0.5 * (lo + hi))
        k = float(describing_function(f, [Aa])[0])
        _, ev, vec, n_l = critical(lp, k, Aa)
        w = abs(ev.imag)
        if w < 1e-6:
            continue
        scale = -1j * Aa / vec[3]          # alphadot = Re(-j A exp(j w t)) = A sin(w t)
        if ev.imag < 0:
            vec, scale = vec.conj(), (-1j * Aa / vec.conj()[3])
        cycles.append(dict(stable=bool(s_lo > 0), rate_amplitude=Aa, omega=w, period=2.0 * math.pi / w,
                           alpha_amplitude_deg=math.degrees(Aa / w),
                           phi_amplitude_deg=math.degrees(Aa * abs(vec[0] / vec[3])),
                           damping_added=k, observer_gain=n_l, observer_y1=complex(vec[F] * scale),
                           observer_peak=min(abs(vec[F] * scale), lp["observer"]["limit"])))
    return cycles, lam, N


def harmonic_balance(lp, f, omega, rate_amplitude, y1, harmonics=HB_HARMONICS, start=None, maxfev=0):
    """The harmonic balance of the cycle with the clamp: the odd harmonics c_k of alphadot and
    y_k of the unclamped f_hat, with c_k + G_vu F_k - G_vd D_k = 0, y_k + G_yu F_k - G_yd D_k = 0,
    F_k, D_k the harmonics of f(alphadot) and of sat_L(y) - y, G_.u the loop's responses to
    a torque at the gimbal, G_.d to one added to f_hat (B_obs).  Unknowns w, b (c_1 = -j b),
    c_3 .. and y_1 ..; Newton with the exact Jacobian, from the first harmonic by the same
    continuation in the higher harmonics as describing.harmonic_balance.  Returns
    dict(omega, period, rate, phi, alpha, f_hat (sampled, one period), residual, harmonics, x)
    or None.  maxfev: root's limit on the evaluations (0: its default; the continuation's steps,
    from a near solution, take few or none converge)."""
    from scipy.optimize import root
    L = lp["observer"]["limit"]
    Fr = lp["observer"]["row"]
    ev, V = np.linalg.eig(lp["A"])
    bu = np.linalg.solve(V, lp["B"].astype(complex))
    bd = np.linalg.solve(V, lp["B_obs"].astype(complex))
    rows = [3, Fr, 0]
    Vu = V[rows] * bu[None, :]
    Vd = V[rows] * bd[None, :]
    n = harmonics
    M = max(256, 16 * n)
    E = _basis(n, M)
    ks = np.arange(1, 2 * n, 2)
    m = 4 * n
    dv = np.zeros((M, m))
    dv[:, 1] = E[:, 0].imag
    dv[:, 2:2 * n:2] = E[:, 1:].real
    dv[:, 3:2 * n:2] = -E[:, 1:].imag
    dy = np.zeros((M, m))
    dy[:, 2 * n::2] = E.real
    dy[:, 2 * n + 1::2] = -E.imag
    dc = np.zeros((n, m), dtype=complex)
    dc[0, 1] = -1j
    dc[np.arange(1, n), np.arange(2, 2 * n, 2)] = 1.0
    dc[np.arange(1, n), np.arange(3, 2 * n, 2)] = 1j
    dyc = np.zeros((n, m), dtype=complex)
    dyc[np.arange(n), np.arange(2 * n, m, 2)] = 1.0
    dyc[np.arange(n), np.arange(2 * n + 1, m, 2)] = 1j

    def unpack(z):
        c = np.empty(n, dtype=complex)
        c[0] = -1j * z[1]
        c[1:] = z[2:2 * n:2] + 1j * z[3:2 * n:2]
        y = z[2 * n::2] + 1j * z[2 * n + 1::2]
        return z[0], c, y

    def fun(z, lam=1.0):
        w, c, y = unpack(z)
        v = np.real(E @ c)
        yt = np.real(E @ y)
        fv = f(v)
        fp = (f(v + HB_STEP) - f(v - HB_STEP)) / (2.0 * HB_STEP)
        F = (2.0 / M) * (E.conj().T @ fv)
        dF = (2.0 / M) * (E.conj().T @ (fp[:, None] * dv))
        sat = np.clip(yt, -L, L)
        D = (2.0 / M) * (E.conj().T @ (sat - yt))
        dp = np.where(np.abs(yt) > L, -1.0, 0.0)
        dD = (2.0 / M) * (E.conj().T @ (dp[:, None] * dy))
        d = 1.0 / (1j * ks[None, :] * w - ev[:, None])
        gu, gd = Vu @ d, Vd @ d
        dgu, dgd = Vu @ (-1j * ks[None, :] * d * d), Vd @ (-1j * ks[None, :] * d * d)
        for g in (gu, gd, dgu, dgd):
            g[:, 1:] *= lam
        r1 = c + gu[0] * F - gd[0] * D
        r2 = y + gu[1] * F - gd[1] * D
        J1 = dc + gu[0][:, None] * dF - gd[0][:, None] * dD
        J1[:, 0] += dgu[0] * F - dgd[0] * D
        J2 = dyc + gu[1][:, None] * dF - gd[1][:, None] * dD
        J2[:, 0] += dgu[1] * F - dgd[1] * D
        out = np.empty(m)
        out[0:2 * n:2], out[1:2 * n:2] = r1.real, r1.imag
        out[2 * n::2], out[2 * n + 1::2] = r2.real, r2.imag
        Jr = np.empty((m, m))
        Jr[0:2 * n:2], Jr[1:2 * n:2] = J1.real, J1.imag
        Jr[2 * n::2], Jr[2 * n + 1::2] = J2.real, J2.imag
        return out, Jr

    def rel(z, lam):
        r = fun(z, lam)[0]
        ysc = max(float(np.max(np.abs(z[2 * n:]))), L, 1e-12)
        return max(float(np.max(np.abs(r[:2 * n]))) / z[1], float(np.max(np.abs(r[2 * n:]))) / ysc)

    def solve(x, lam):
        with np.errstate(all="ignore"):
            z = root(fun, x, args=(lam,), jac=True, method="hybr", options=dict(maxfev=maxfev)).x
        if not (np.all(np.isfinite(z)) and z[0] > 0 and z[1] > 0):
            return None
        return z if rel(z, lam) < HB_TOLERANCE else None

    if start is not None:
        x = solve(np.asarray(start, dtype=float), 1.0)
    else:
        y0 = np.zeros(2 * n)
        y0[0], y0[1] = y1.real, y1.imag
        x = np.concatenate([[omega, rate_amplitude], np.zeros(2 * (n - 1)), y0])
        lam, step = 0.0, HB_LAMBDA_STEP
        x = solve(x, 0.0) if solve(x, 0.0) is not None else x
        while x is not None and lam < 1.0:
            nxt = min(1.0, lam + step)
            z = solve(x, nxt)
            if z is not None:
                x, lam, step = z, nxt, min(2.0 * step, HB_LAMBDA_STEP)
            elif step > HB_LAMBDA_STEP / 64:
                step /= 2.0
            else:
                x = None
    if x is None:
        return None
    w, c, y = unpack(x)
    res = rel(x, 1.0)
    M = max(1024, 16 * n)
    E = _basis(n, M)
    yt = np.real(E @ y)
    Fk = (2.0 / M) * (E.conj().T @ f(np.real(E @ c)))
    Dk = (2.0 / M) * (E.conj().T @ (np.clip(yt, -L, L) - yt))
    d = 1.0 / (1j * ks[None, :] * w - ev[:, None])
    phi_k = -(Vu[2] @ d) * Fk + (Vd[2] @ d) * Dk
    return dict(omega=w, period=2.0 * math.pi / w, rate=np.real(E @ c), phi=np.real(E @ phi_k),
                alpha=np.real(E @ (c / (1j * ks * w))), f_hat=np.clip(yt, -L, L), residual=res,
                harmonics=n, x=x)


def balance(cart, lp, comp, dt, cycle):
    """harmonic_balance from a first-harmonic cycle; where Newton does not converge (a sharp
    friction law), by continuation from a wider law, as describing._balance."""
    f = effective_friction(cart, lp, comp, dt)[0]
    hb = harmonic_balance(lp, f, cycle["omega"], cycle["rate_amplitude"], cycle["observer_y1"])
    if hb is not None:
        return hb
    gm = cart.gimbal_motor
    x = None
    for wc in gm.omega_c * np.geomspace(HB_WIDEN, 1.0, HB_WIDEN_STEPS):
        wide = cart.with_(gimbal_motor=dataclasses.replace(gm, omega_c=float(wc)))
        fw = effective_friction(wide, lp, comp, dt)[0]
        if x is None:
            st = [c for c in first_harmonic(lp, fw)[0] if c["stable"]]
            if not st:
                return None
            hb = harmonic_balance(lp, fw, st[-1]["omega"], st[-1]["rate_amplitude"], st[-1]["observer_y1"])
        else:
            hb = harmonic_balance(lp, fw, None, None, None, start=x)
        if hb is None:
            return None
        x = hb["x"]
    return hb


def with_limit(lp, limit):
    """The loop lp with the observer's limit set to `limit` (the linear part is the same)."""
    return dict(lp, observer=dict(lp["observer"], limit=float(limit)))


def continue_in_limit(cart, gains, lp, comp, dt, rate_cutoff_hz, psidot, f, torque_scale,
                      harmonics=CONTINUATION_HARMONICS):
    """The cycle the clamp leaves, where the first harmonic finds none: from limit 0 (the observer
    clamped to nothing: the loop without it, whose cycle describing.py finds; f_hat then follows
    from the cycle linearly) to the observer's limit by natural continuation of the harmonic
    balance in the limit, steps from torque_scale/8 halving where Newton fails.  (hb, None) at
    the limit, or (None, L) with L the largest limit the cycle was followed to (past it the
    stable cycle ends: a fold), (None, None) if there is no cycle at limit 0."""
    from .describing import _balance, _first_harmonic, loop
    if not torque_scale > 0:
        return None, None
    target = lp["observer"]["limit"]
    off = dataclasses.replace(comp, observer_hz=0)
    lp_off = loop(cart, gains, off, dt, rate_cutoff_hz, psidot)
    start = _first_harmonic(lp_off, f)
    if not start:
        return None, None
    c0 = max(start, key=lambda c: c["rate_amplitude"])
    hb0 = _balance(cart, lp_off, off, dt, c0["omega"], c0["rate_amplitude"])
    if hb0 is None:
        return None, None
    # the rate's harmonics from it, f_hat's from the loop with the observer at limit 0:
    # y = G_yu (-F) + G_yd (-y)
    w = hb0["omega"]
    n0 = hb0["harmonics"]
    n = min(harmonics, n0)
    z0 = hb0["x"]
    c = np.empty(n, dtype=complex)
    c[0] = -1j * z0[1]
    c[1:] = z0[2:2 * n:2] + 1j * z0[3:2 * n:2]
    Mt = max(256, 16 * n)
    E = _basis(n, Mt)
    Fk = (2.0 / Mt) * (E.conj().T @ f(np.real(E @ c)))
    ks = np.arange(1, 2 * n, 2)
    Fr = lp["observer"]["row"]
    R = np.array([np.linalg.solve(1j * k * w * np.eye(len(lp["B"])) - lp["A"],
                                  np.stack([lp["B"], lp["B_obs"]], axis=1).astype(complex))[Fr] for k in ks])
    y = -R[:, 0] * Fk / (1.0 + R[:, 1])
    x = np.concatenate([[w, z0[1]], z0[2:2 * n], np.stack([y.real, y.imag], axis=1).ravel()])
    hb = harmonic_balance(with_limit(lp, 0.0), f, None, None, None, harmonics=n, start=x)
    if hb is None:
        return None, None
    L, step, x = 0.0, torque_scale / CONTINUATION_FIRST, hb["x"]
    while L < target:
        nxt = min(target, L + step)
        h = harmonic_balance(with_limit(lp, nxt), f, None, None, None, harmonics=n, start=x,
                             maxfev=CONTINUATION_MAXFEV)
        if h is not None:
            hb, x, L = h, h["x"], nxt
            step = min(2.0 * step, torque_scale / CONTINUATION_FIRST * 4.0)
        elif step > torque_scale / CONTINUATION_SMALLEST:
            step /= 2.0
        else:
            return None, L
    return hb, None

