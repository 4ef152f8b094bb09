"""The limit cycle the gimbal's Coulomb friction leaves, by describing function.

The plant's gearhead friction at the gimbal axis is N tau_c tanh(N alphadot / omega_c)
(motor.py): a smoothed relay.  Near zero rate it is a heavy damping, N^2 tau_c/omega_c,
far larger than the law's C_alpha; the law is designed for C_alpha and is unstable with
that much extra damping (the K_phi window's lower end grows with the damping), so a small
motion grows.  Far from zero the friction is a constant torque that adds little damping,
so a large motion decays.  In between is a limit cycle, and the describing function finds
it: with the gimbal rate alphadot = A sin(w t), the friction's fundamental is N(A) alphadot
with

    N(A) = 1/(pi A) * integral over one period of f(A sin th) sin th dth,

and the cycle is where the linear loop with the extra damping N(A) has a pair of poles on
the imaginary axis: 1 + N(A) G(jw) = 0, G the loop from a torque at the gimbal axis to
alphadot.  It is stable where the poles move left as A grows (a larger motion decays, a
smaller one grows).

The linear loop (loop()) is the paper's law through the real actuator, about x = 0:
    the corrected linear plant (linear.py) with k5 holding N^2 J_m, the back-EMF and viscous
    damping C_m of the driven motor acting on the true rate; the law's angles and rates
    from the sensors (the tilt sensor's first-order low-pass, the rates from the per-tick
    difference through the firmware's first-order rate filter when rate_cutoff_hz is given);
    the 1 ms tick as delays (half a tick for the zero-order hold, another half for the
    difference of the rates), each a first-order Pade; the compensation's viscous part on
    the filtered rate; with the disturbance observer on, the observer (observer_model(): its
    discrete filter and model k5, C_m, H, on the same rates and the applied torque through the
    same filter).  Quantization is not in it (it is not linear): the check against the
    nonlinear plant with quantized sensors is in the tests, docs/friction.md and docs/model.md.
    loop_stability() gives its poles and margins at rest (no friction).

The nonlinearity (net_friction()) is the plant's friction minus the compensation's smoothed
sign of the rate (taken on the true rate: the rate filter's lag at the cycle's frequency is
a few milliradians).  The square-wave dither is handled by the dither-averaged (dual-input)
describing function: the dither drives a fast periodic gimbal rate d(t) (computed from the
linear loop's response at the square wave's odd harmonics), and the slow motion sees the
friction averaged over it, f_d(v) = mean over t of f(v + d(t)), which is nearly linear and
flat for |v| below d's amplitude.  Where the dither removes the cycle the analysis says
"none".  The observer's limit |f^| <= obs_max is a second nonlinearity (observerclamp.py).
"""

import dataclasses
import math

import numpy as np

from .compensation import NONE
from .gains import as_gains
from .linear import damping, open_loop
from .motor import motor_damping
from .sensors import tilt_cutoff

# amplitudes of the gimbal rate scanned, rad/s (the cycle's rate amplitude; 1e-5 is far
# inside any smoothing band, 20 rad/s is beyond any motion the cart survives)
A_MIN, A_MAX, A_POINTS = 1e-5, 20.0, 240
# samples of one period for the describing-function integral and of the dither's waveform
THETA_POINTS = 1024
DITHER_SAMPLES = 400
DITHER_HARMONICS = 199          # odd harmonics 1, 3, .. 199 of the square wave
DITHER_ITERATIONS = 60
DITHER_TABLE = 3000              # points of the averaged friction's table on each side of zero
# the harmonic balance: odd harmonics 1 .. 2 n - 1 of the cycle, and the largest residual
# (relative to the fundamental) accepted as converged
HB_HARMONICS = 48
HB_LAMBDA_STEP = 0.25
HB_TOLERANCE = 1e-6
# the continuation for a sharp law: from HB_WIDEN times its width down to its own in HB_WIDEN_STEPS
HB_WIDEN, HB_WIDEN_STEPS = 10.0, 8
HB_STEP = 1e-8                  # rad/s: the step of f's derivative in the Jacobian


def _pade_delay(tau):
    """a of the first-order Pade of exp(-s tau): y = 2 z - u with z' = a (u - z)."""
    return 2.0 / tau


def observer_model(cart, comp, dt=1e-3, observer_cart=None):
    """The disturbance observer's continuous equivalent, or None with it off.

    The firmware's recursion (firmware/logic/observer.h, compensation.DisturbanceObserver)
    f_k = (1 - a) f_k-1 + a w_k - G (r_k - r_k-1), w = m - C_m r + H s, is
    f = Q(z) (w - (G/a) (1 - 1/z) r) with Q(z) = a / (1 - (1 - a)/z).  Mapped with 1/z = 1 - s dt
    (backward Euler, which Q(z) is: its phase at 50 Hz within a degree for f_Q = 160 Hz, where
    the pole-matched 2 pi f_Q / (s + 2 pi f_Q) lags 7 degrees more):
        f = (w - k5_eff s r) / (1 + s tau),  tau = dt (1 - a)/a,  k5_eff = G dt / a.
    With a = 1 - exp(-2 pi f_Q dt), G = (1 - a) k5 2 pi f_Q: k5_eff = k5 2 pi f_Q tau, which is
    k5 for f_Q << 1/dt and 0.58 k5 at 160 Hz (the discrete observer's model of the gimbal
    is lighter than its k5).  k5, C_m, H: the observer's model, from `observer_cart` (default
    the plant's cart, as the firmware's obs_* defaults are the cart file's; a cart or a dict, see
    observer_parameters())."""
    if not comp.observer_hz:
        return None
    model = observer_parameters(cart if observer_cart is None else observer_cart)
    a = 1.0 - math.exp(-2.0 * math.pi * comp.observer_hz * dt)
    G = (1.0 - a) * model["k5"] * 2.0 * math.pi * comp.observer_hz
    tau = dt * (1.0 - a) / a
    return dict(model, hz=float(comp.observer_hz), limit=float(comp.observer_max), a=a, G=G, tau=tau,
                k5_eff=G * dt / a, model_is_plant=observer_cart is None)


def observer_parameters(model):
    """dict(k5, C_m, H) of the observer's model: a cart's (its k5, motor damping, H at its wheel
    speed, as compensation.DisturbanceObserver takes them), or a dict with those keys."""
    if isinstance(model, dict):
        return dict(k5=float(model["k5"]), C_m=float(model["C_m"]), H=float(model["H"]))
    return dict(k5=float(model.k["k5"]), C_m=float(motor_damping(model.gimbal_motor, model.bridge)),
                H=float(model.H))


def loop(cart, gains, comp=None, dt=1e-3, rate_cutoff_hz=None, psidot=None, observer_cart=None):
    """The linearized loop from a torque u at the gimbal axis (added to M_u) to the state.

    Returns dict(A, B, names, observer): x' = A x + B u, x = (phi, alpha, phidot, alphadot,
    tilt, rate_phi, rate_alpha, z_rate, z_hold) and, with the disturbance observer on
    (comp.observer_hz), (m, f_hat): the applied torque through the rate filter and the
    observer's estimate (observer_model()); x[3] is alphadot, x[0] phi; observer: the
    observer's model (None when off) with "row", the state's index of f_hat; B_obs: the input
    of a torque added to f_hat where the law takes it (the clamp, observerclamp.py).  See the module
    docstring for what it holds.
    """
    G = as_gains(gains)
    comp = NONE if comp is None else comp
    pd = cart.psidot if psidot is None else float(psidot)
    A0, Bu = open_loop(cart, pd)
    b = Bu[3, 0]                                   # 1/k5
    Cm = motor_damping(cart.gimbal_motor, cart.bridge)
    wt = tilt_cutoff(cart)
    ob = observer_model(cart, comp, dt, observer_cart)
    # the rate filter y += a (x - y) per tick is a pole at -ln(1 - a)/dt = 2 pi fc; without
    # it the rates are the per-tick difference, a delay of half a tick and nothing else
    wf = None if rate_cutoff_hz is None else 2.0 * math.pi * rate_cutoff_hz
    p = _pade_delay(dt / 2.0)
    n = 9 if ob is None else 11
    A = np.zeros((n, n))
    A[:4, :4] = A0
    PHI, ALPHA, PHID, ALPHAD, TILT, RP, RA, ZR, ZM = range(9)
    A[TILT, PHI], A[TILT, TILT] = wt, -wt
    # the measured rates: d/dt of the measured angles (tilt' and alphadot), low-passed
    tilt_rate = np.zeros(n)
    tilt_rate[PHI], tilt_rate[TILT] = wt, -wt
    alpha_rate = np.zeros(n)
    alpha_rate[ALPHAD] = 1.0
    if wf is None:
        # no filter: the rate "states" follow their input at once (a very fast pole)
        wf = 1e6
    A[RP] += wf * tilt_rate
    A[RP, RP] -= wf
    A[RA] += wf * alpha_rate
    A[RA, RA] -= wf
    # the law, rates part (delayed half a tick more) and angles part
    m_rate = np.zeros(n)
    m_rate[RP] = G.K_phidot
    m_rate[RA] = -(G.C_alpha - Cm) + comp.viscous
    if ob is not None:
        # the observer's inputs are the law's: the rates and m (the applied torque through the
        # same filter, as the rates are the angles' differences through it), so f_hat is
        # computed from RP, RA, M and added to the law where its rates part is, delayed with it
        M, F = 9, 10
        m_rate[F] = 1.0
    A[ZR] += p * m_rate
    A[ZR, ZR] -= p
    m_rate_d = -m_rate.copy()
    m_rate_d[ZR] += 2.0                            # 2 z - u
    m_tot = m_rate_d.copy()
    m_tot[ALPHA] += -G.K_alpha
    m_tot[TILT] += G.K_phi
    A[ZM] += p * m_tot
    A[ZM, ZM] -= p
    m_applied = -m_tot
    m_applied[ZM] += 2.0
    if ob is not None:
        A[M] += wf * m_applied
        A[M, M] -= wf
        # tau f' = m - C_m r + H s - k5_eff r' - f, r' the rate state's own derivative
        w = np.zeros(n)
        w[M], w[RA], w[RP] = 1.0, -ob["C_m"], ob["H"]
        w -= ob["k5_eff"] * A[RA]
        w[F] -= 1.0
        A[F] = w / ob["tau"]
        ob = dict(ob, row=F)
    # the gimbal: alphadd += (M_applied - C_m alphadot + u)/k5
    A[ALPHAD] += b * m_applied
    A[ALPHAD, ALPHAD] -= b * Cm
    B = np.zeros(n)
    B[ALPHAD] = b
    names = ("phi", "alpha", "phidot", "alphadot", "tilt", "rate_phi", "rate_alpha", "z_rate", "z_hold")
    B_obs = None
    if ob is not None:
        names += ("m", "f_hat")
        # a torque d added to the observer's output where the law takes it (the clamp's
        # correction sat(f_hat) - f_hat): every row f_hat enters but its own
        B_obs = A[:, F].copy()
        B_obs[F] = 0.0
    return dict(A=A, B=B, names=names, observer=ob, B_obs=B_obs)


# the loop's slow poles shown in the text (the filters' and the delays' are far left)
SLOW_POLES = 6
MARGIN_FACTORS = np.geomspace(1e-3, 1e3, 241)
MARGIN_BISECTIONS = 40


def _loop_rightmost(cart, gains, comp, dt, rate_cutoff_hz, psidot, observer_cart):
    return float(np.max(np.linalg.eigvals(loop(cart, gains, comp, dt, rate_cutoff_hz, psidot, observer_cart)["A"]).real))


def _factor_range(stable):
    """(lo, hi): the factors m about 1 with stable(m) (None = beyond MARGIN_FACTORS' ends), or
    None if stable(1) is false."""
    if not stable(1.0):
        return None
    s = np.array([stable(m) for m in MARGIN_FACTORS])
    i1 = int(np.searchsorted(MARGIN_FACTORS, 1.0))
    edges = []
    for direction in (-1, 1):
        i = i1 if direction == 1 else i1 - 1
        while 0 <= i < len(MARGIN_FACTORS) and s[i]:
            i += direction
        if not 0 <= i < len(MARGIN_FACTORS):
            edges.append(None)
            continue
        good, bad = 1.0, float(MARGIN_FACTORS[i])
        for _ in range(MARGIN_BISECTIONS):
            mid = math.sqrt(good * bad)
            if stable(mid):
                good = mid
            else:
                bad = mid
        edges.append(good)
    return tuple(edges)


def loop_stability(cart, gains, comp=None, dt=1e-3, rate_cutoff_hz=40.0, psidot=None, observer_cart=None):
    """The linearized loop of loop() (the law through the actuator, sensors, rate filter and the
    tick's delays, the disturbance observer if on; the friction not in it) at rest: its poles,
    decay rate, damping, the factors each gain (and, with the observer, its model's k5) may
    be scaled by with the loop still stable, and the flywheel speed it stays stable down to
    (_stable_down_to_rpm).  A JSON-ready dict."""
    G = as_gains(gains)
    comp = NONE if comp is None else comp
    lp = loop(cart, G, comp, dt, rate_cutoff_hz, psidot, observer_cart)
    p = np.linalg.eigvals(lp["A"])
    p = p[np.argsort(-p.real)]
    zeta = damping(p)
    slow = p[np.argsort(np.abs(p))][:SLOW_POLES]
    slow = slow[np.argsort(-slow.real)]
    base = G.as_dict()

    def scaled(name):
        def st(m):
            g = dict(base)
            g[name] = base[name] * m
            return _loop_rightmost(cart, g, comp, dt, rate_cutoff_hz, psidot, observer_cart) < 0
        return st

    margins = {name: _factor_range(scaled(name)) for name in ("K_alpha", "C_alpha", "K_phi", "K_phidot")
               if base[name] != 0.0}
    ob = lp["observer"]
    obs = None
    down = _stable_down_to_rpm(cart, G, comp, dt, rate_cutoff_hz, psidot, observer_cart)
    if ob is not None:
        model = observer_parameters(cart if observer_cart is None else observer_cart)

        def k5_scaled(m):
            return _loop_rightmost(cart, G, comp, dt, rate_cutoff_hz, psidot, dict(model, k5=model["k5"] * m)) < 0
        obs = dict((k, ob[k]) for k in ("hz", "limit", "k5", "C_m", "H", "k5_eff", "tau", "model_is_plant"))
        obs["k5_margin"] = _factor_range(k5_scaled)
    return dict(states=list(lp["names"]), stable=bool(p.real.max() < 0),
                poles=[[float(z.real), float(z.imag)] for z in p],
                slow_poles=[[float(z.real), float(z.imag)] for z in slow],
                decay_rate=float(-p.real.max()), min_damping=float(zeta.min()),
                gain_margins={k: (None if v is None else list(v)) for k, v in margins.items()},
                observer=obs, rate_cutoff_hz=rate_cutoff_hz, dt=dt, stable_down_to_rpm=down,
                wheel_rpm=cart.Omega * 60.0 / (2.0 * math.pi))


SPEED_STEP_RPM = 25.0


def _stable_down_to_rpm(cart, gains, comp, dt, rate_cutoff_hz, psidot, observer_cart):
    """The lowest flywheel speed (rpm) from which up to the cart's the loop stays stable: the
    plant's H at that speed, the observer's model H at the cart's (the firmware's obs_h is
    one number).  Stepped down by SPEED_STEP_RPM, then bisected; None if the loop is unstable
    at the cart's speed, 0 if stable down to a stopped wheel."""
    rpm = cart.Omega * 60.0 / (2.0 * math.pi)
    model = cart if observer_cart is None else observer_cart

    def stable(r):
        c = cart.with_(Omega=r * 2.0 * math.pi / 60.0)
        return _loop_rightmost(c, gains, comp, dt, rate_cutoff_hz, psidot, model) < 0

    if not stable(rpm):
        return None
    good = rpm
    while good > SPEED_STEP_RPM and stable(good - SPEED_STEP_RPM):
        good -= SPEED_STEP_RPM
    if good <= SPEED_STEP_RPM:
        return 0.0
    bad = good - SPEED_STEP_RPM
    for _ in range(12):
        mid = 0.5 * (good + bad)
        if stable(mid):
            good = mid
        else:
            bad = mid
    return float(good)


def response(lp, w):
    """Frequency response (complex state vector per unit u) of the loop at w rad/s."""
    A, B = lp["A"], lp["B"]
    return np.linalg.solve(1j * w * np.eye(len(B)) - A, B.astype(complex))


def _responses(lp, rows=(0, 3)):
    """A function w (array) -> the responses of the given states, shape (len(rows), len(w)),
    from one eigendecomposition of the loop (the harmonic balance asks for many frequencies)."""
    ev, V = np.linalg.eig(lp["A"])
    beta = np.linalg.solve(V, lp["B"].astype(complex))
    Vr = V[list(rows)] * beta[None, :]

    def at(w):
        w = np.atleast_1d(np.asarray(w, dtype=float))
        return Vr @ (1.0 / (1j * w[None, :] - ev[:, None]))
    return at


def friction_parameters(cart):
    """(Tc, wc): the plant's friction N tau_c and its smoothing width omega_c/N at the gimbal axis."""
    gm = cart.gimbal_motor
    return gm.N * gm.tau_c, gm.omega_c / gm.N


def net_friction(cart, comp=None):
    """f(v) (vectorized): the friction torque opposing the gimbal rate v, minus the
    compensation's smoothed sign (its viscous part is in the linear loop)."""
    Tc, wc = friction_parameters(cart)
    comp = NONE if comp is None else comp

    def f(v):
        v = np.asarray(v, dtype=float)
        out = Tc * np.tanh(v / wc)
        if comp.coulomb:
            out = out - comp.coulomb * np.clip(v / comp.width, -1.0, 1.0)
        return out
    return f


def dither_waveform(lp, comp, dt=1e-3, friction=None):
    """The gimbal rate the square-wave dither drives (rad/s), DITHER_SAMPLES samples of one period.

    The linear loop's response to the square wave at its odd harmonics; with `friction`
    (f(v), the torque opposing the rate) the friction acts on the dither's own motion too
    (with no slow motion under it), found by a damped fixed-point iteration on the harmonics:
    where the friction is a good part of the dither's amplitude it shrinks the motion a lot."""
    period = 2.0 * comp.dither_ticks * dt
    w0 = 2.0 * math.pi / period
    ks = np.arange(1, DITHER_HARMONICS + 1, 2)
    h = _responses(lp, rows=(3,))(ks * w0)[0]
    E = np.exp(1j * np.outer(np.arange(DITHER_SAMPLES) * 2.0 * math.pi / DITHER_SAMPLES, ks))
    S = 4.0 * comp.dither / (math.pi * ks) * -1j          # the square wave: Re sum S_k exp(j k th)
    d = np.real(E @ (h * S))
    if friction is None:
        return d
    for _ in range(DITHER_ITERATIONS):
        F = (2.0 / DITHER_SAMPLES) * (E.conj().T @ friction(d))
        d = 0.5 * d + 0.5 * np.real(E @ (h * (S - F)))
    return d


def effective_friction(cart, lp, comp=None, dt=1e-3):
    """The nonlinearity the slow motion sees: net_friction, averaged over the dither's rate if any."""
    comp = NONE if comp is None else comp
    f = net_friction(cart, comp)
    if not comp.dither:
        return f, None
    d = dither_waveform(lp, comp, dt, net_friction(cart, comp))
    # the average tabulated once (log-spaced about zero) and interpolated: the scans call it
    # on hundreds of thousands of rates
    pos = np.geomspace(1e-7, 2.0 * (A_MAX + float(np.max(np.abs(d)))), DITHER_TABLE)
    grid = np.concatenate([-pos[::-1], [0.0], pos])
    table = np.array([f(v + d).mean() for v in grid])

    def fd(v):
        return np.interp(np.asarray(v, dtype=float), grid, table)
    return fd, d


def describing_function(f, amplitudes):
    """N(A) for each A: the fundamental of f(A sin th) over A (f odd, static)."""
    th = (np.arange(THETA_POINTS) + 0.5) * 2.0 * math.pi / THETA_POINTS
    s = np.sin(th)
    A = np.asarray(amplitudes, dtype=float)
    y = f(A[:, None] * s[None, :])
    return 2.0 * (y * s).mean(axis=1) / A


def _critical(lp, k):
    """(largest real part, its eigenvalue, eigenvector) of the loop with extra damping k."""
    A = lp["A"] - k * np.outer(lp["B"], np.eye(len(lp["B"]))[3])
    ev, V = np.linalg.eig(A)
    i = int(np.argmax(ev.real))
    return float(ev[i].real), ev[i], V[:, i]


def _basis(n, M):
    """exp(j k th) at M samples of one period, k = 1, 3, .. 2 n - 1: shape (M, n)."""
    th = np.arange(M) * 2.0 * math.pi / M
    return np.exp(1j * np.outer(th, np.arange(1, 2 * n, 2)))


def _harmonics(y, n):
    """The first n odd complex harmonics of one period of samples y (y ~ Re sum F_k exp(j k th))."""
    F = np.fft.rfft(y) * 2.0 / len(y)
    return F[1:2 * n:2]


def _converged(fun, z):
    if not (np.all(np.isfinite(z)) and z[0] > 0 and z[1] > 0):
        return False
    return float(np.max(np.abs(fun(z)[0])) / z[1]) < HB_TOLERANCE


def harmonic_balance(lp, f, omega, rate_amplitude, harmonics=HB_HARMONICS, start=None):
    """Refine a first-harmonic cycle with the odd harmonics 1, 3, .. 2 n - 1 of the gimbal rate.

    The cycle's rate is v(t) = Re sum c_k exp(j k w t); it is periodic in the loop when every
    harmonic balances, r_k = c_k + G(j k w) F_k = 0, F_k the harmonics of f(v(t)).  The
    unknowns are w, b with c_1 = -j b (which fixes the phase) and c_3 .. c_(2n-1); Newton
    (scipy's hybr with the exact Jacobian).  From the describing function's answer it goes
    by continuation: the harmonics above the first pass through the loop scaled by lam,
    lam from 0 (the describing function itself) to 1, in steps that halve where Newton
    fails.  Returns dict(omega, period, rate, phi, alpha (sampled waveforms of one period),
    residual, harmonics, x: the solution, a start for a neighbouring problem) or None if it
    did not converge.
    """
    from scipy.optimize import root
    ev, V = np.linalg.eig(lp["A"])
    beta = np.linalg.solve(V, lp["B"].astype(complex))
    Vr = V[[0, 3]] * beta[None, :]
    n = harmonics
    M = max(256, 16 * n)
    E = _basis(n, M)
    ks = np.arange(1, 2 * n, 2)
    # dv/dz for z = (w, b, re c_3, im c_3, ...): v = Re(E c)
    dv = np.zeros((M, 2 * n))
    dv[:, 1] = E[:, 0].imag
    dv[:, 2::2] = E[:, 1:].real
    dv[:, 3::2] = -E[:, 1:].imag
    dc = np.zeros((n, 2 * n), dtype=complex)
    dc[0, 1] = -1j
    dc[np.arange(1, n), np.arange(2, 2 * n, 2)] = 1.0
    dc[np.arange(1, n), np.arange(3, 2 * n, 2)] = 1j

    def unpack(z):
        c = np.empty(n, dtype=complex)
        c[0] = -1j * z[1]
        c[1:] = z[2::2] + 1j * z[3::2]
        return z[0], c

    def fun(z, lam=1.0):
        w, c = unpack(z)
        v = np.real(E @ c)
        fv = f(v)
        fp = (f(v + HB_STEP) - f(v - HB_STEP)) / (2.0 * HB_STEP)
        F = (2.0 / M) * (E.conj().T @ fv)
        dF = (2.0 / M) * (E.conj().T @ (fp[:, None] * dv))
        d = 1.0 / (1j * ks[None, :] * w - ev[:, None])
        g = Vr[1] @ d
        dg = Vr[1] @ (-1j * ks[None, :] * d * d)
        g[1:] *= lam
        dg[1:] *= lam
        r = c + g * F
        J = dc + g[:, None] * dF
        J[:, 0] += dg * F
        out = np.empty(2 * n)
        out[0::2], out[1::2] = r.real, r.imag
        Jr = np.empty((2 * n, 2 * n))
        Jr[0::2], Jr[1::2] = J.real, J.imag
        return out, Jr

    def solve(x, lam):
        with np.errstate(all="ignore"):
            z = root(fun, x, args=(lam,), jac=True, method="hybr").x
        return z if _converged(lambda q: fun(q, lam), z) else None

    if start is not None:
        x = solve(np.asarray(start, dtype=float), 1.0)
    else:
        x = np.concatenate([[omega, rate_amplitude], np.zeros(2 * (n - 1))])
        lam, step = 0.0, HB_LAMBDA_STEP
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
    w, c = unpack(x)
    res = float(np.max(np.abs(fun(x)[0])) / x[1])
    M = max(1024, 16 * n)
    E = _basis(n, M)
    Fk = (2.0 / M) * (E.conj().T @ f(np.real(E @ c)))
    phi_k = -(Vr[0] @ (1.0 / (1j * ks[None, :] * w - ev[:, None]))) * Fk
    return dict(omega=w, period=2.0 * math.pi / w, rate=np.real(E @ c), phi=np.real(E @ phi_k),
                alpha=np.real(E @ (c / (1j * ks * w))), residual=res, harmonics=n, x=x)


def _balance(cart, lp, comp, dt, omega, rate_amplitude):
    """harmonic_balance for the cart's friction; where Newton does not converge from the first
    harmonic (a sharp friction law: nearly a relay), by continuation from a wider law."""
    f = effective_friction(cart, lp, comp, dt)[0]
    hb = harmonic_balance(lp, f, omega, rate_amplitude)
    if hb is not None:
        return hb
    gm = cart.gimbal_motor
    widths = gm.omega_c * np.geomspace(HB_WIDEN, 1.0, HB_WIDEN_STEPS)
    x = None
    for wc in widths:
        wide = cart.with_(gimbal_motor=dataclasses.replace(gm, omega_c=float(wc)))
        fw = effective_friction(wide, lp, comp, dt)[0]
        if x is None:
            pr = _first_harmonic(lp, fw)
            if not pr:
                return None
            hb = harmonic_balance(lp, fw, pr[-1]["omega"], pr[-1]["rate_amplitude"])
        else:
            hb = harmonic_balance(lp, fw, None, None, start=x)
        if hb is None:
            return None
        x = hb["x"]
    return hb


def _state_waveform(lp, f, hb, row):
    """One period of state `row` in the cycle hb (harmonic_balance's answer), sampled as its rate."""
    n = hb["harmonics"]
    x = hb["x"]
    c = np.empty(n, dtype=complex)
    c[0] = -1j * x[1]
    c[1:] = x[2::2] + 1j * x[3::2]
    M = len(hb["rate"])
    E = _basis(n, M)
    Fk = (2.0 / M) * (E.conj().T @ f(np.real(E @ c)))
    ks = np.arange(1, 2 * n, 2)
    g = np.array([np.linalg.solve(1j * k * hb["omega"] * np.eye(len(lp["B"])) - lp["A"], lp["B"].astype(complex))[row]
                  for k in ks])
    return np.real(E @ (-g * Fk))


def _half_range(y):
    return 0.5 * float(np.max(y) - np.min(y))


def _first_harmonic(lp, f, full=False):
    """The intersections 1 + N(A) G(jw) = 0 (first harmonic only), smallest amplitude first.

    Found as the amplitudes at which the loop with the extra damping N(A) has its rightmost
    poles on the imaginary axis (scanned, then bisected).  A cycle is stable where those
    poles are in the right half plane below it and in the left above it."""
    amps = np.geomspace(A_MIN, A_MAX, A_POINTS)
    N = describing_function(f, amps)
    lam = np.array([_critical(lp, k)[0] for k in N])
    cycles = []
    for i in np.nonzero(np.sign(lam[:-1]) != np.sign(lam[1:]))[0]:
        lo, hi = math.log(amps[i]), math.log(amps[i + 1])
        s_lo = lam[i]
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            v = _critical(lp, float(describing_function(f, [math.exp(mid)])[0]))[0]
            if (v > 0) == (s_lo > 0):
                lo = mid
            else:
                hi = mid
        Aa = math.exp(0.5 * (lo + hi))
        k = float(describing_function(f, [Aa])[0])
        _, ev, vec = _critical(lp, k)
        w = abs(ev.imag)
        if w < 1e-6:
            continue          # a real pole crossing: a drift, not an oscillation
        ratio = abs(vec[0] / vec[3])
        cycles.append(dict(stable=bool(s_lo > 0), rate_amplitude=Aa, omega=w, period=2.0 * math.pi / w,
                           alpha_amplitude_deg=math.degrees(Aa / w), phi_amplitude_deg=math.degrees(Aa * ratio),
                           damping_added=k))
    if full:
        return cycles, lam, N
    return [c for c in cycles if c["stable"]]


def predict(cart, gains, comp=None, dt=1e-3, rate_cutoff_hz=40.0, psidot=None, refine=True, observer_cart=None):
    """The describing-function prediction, as a JSON-ready dict.

    cycles: every amplitude at which the loop with N(A) has a pair of poles on the
    imaginary axis, each with its stability; limit_cycle: the stable one of largest
    amplitude (what the cart settles into), or None; verdict: "none", "cycle",
    "unstable" (the linear loop itself), "grows" (no bounded cycle in the range scanned).
    With the disturbance observer on (comp.observer_hz) it is in the loop (loop(),
    observer_model(); its model from observer_cart, default the plant's) and its limit
    |f^| <= observer_max is the second nonlinearity (observerclamp.py): where the first
    harmonic finds no cycle and the limit is below CLAMP_SCAN times the gimbal friction, the
    clamp's cycle is followed from limit 0 (observerclamp.continue_in_limit); "observer" says
    what was done.  A cycle whose alpha is within QUANTIZATION_COUNTS of the gimbal encoder's
    resolution is flagged (quantization, not in the loop, then sets the motion).
    refine=False skips the harmonic balance (the verdict is the same, the figures first-harmonic).
    """
    comp = NONE if comp is None else comp
    Tc, wc = friction_parameters(cart)
    lp = loop(cart, gains, comp, dt, rate_cutoff_hz, psidot, observer_cart)
    f, d = effective_friction(cart, lp, comp, dt)
    ob = lp["observer"]
    if ob is None:
        cycles, lam, N = _first_harmonic(lp, f, full=True)
    else:
        from . import observerclamp
        cycles, lam, N = observerclamp.first_harmonic(lp, f)
    lin = _critical(lp, 0.0)[0]
    for c in cycles:
        if not (c["stable"] and refine):
            continue
        if ob is None:
            hb = _balance(cart, lp, comp, dt, c["omega"], c["rate_amplitude"])
        else:
            # the observer's linear loop first; where its estimate stays inside the limit that
            # is the answer (the clamp's balance has twice the unknowns)
            hb = None
            if c["observer_gain"] >= 1.0:
                hb = _balance(cart, lp, comp, dt, c["omega"], c["rate_amplitude"])
                if hb is not None:
                    hb["f_hat"] = _state_waveform(lp, f, hb, ob["row"])
                    if np.max(np.abs(hb["f_hat"])) > ob["limit"]:
                        hb = None
            if hb is None:
                hb = observerclamp.balance(cart, lp, comp, dt, c)
            if hb is None and c["observer_gain"] < 1.0:
                # the clamp's balance did not converge from the first harmonic: from limit 0
                hb = observerclamp.continue_in_limit(cart, gains, lp, comp, dt, rate_cutoff_hz, psidot, f, Tc)[0]
                if hb is not None:
                    c["found_by"] = "continuation in the limit"
        c["harmonics"] = 1
        c["first_harmonic"] = dict((k, c[k]) for k in ("omega", "period", "alpha_amplitude_deg", "phi_amplitude_deg"))
        c["harmonic_balance"] = hb is not None
        if hb is not None:
            _from_balance(c, hb)
    for c in cycles:
        c.pop("observer_y1", None)          # complex: not for JSON
        if ob is not None:
            c["observer_clamped"] = bool(c["observer_peak"] >= ob["limit"] * (1.0 - 1e-9))
    stable = [c for c in cycles if c["stable"]]
    if lin > 0 and not cycles:
        verdict = "unstable"
    elif lam[-1] > 0:
        verdict = "grows"
    elif stable:
        verdict = "cycle"
    else:
        verdict = "none"
    observer = None
    if ob is not None:
        observer = dict((k, ob[k]) for k in ("hz", "limit", "k5", "C_m", "H", "k5_eff", "tau", "model_is_plant"))
        observer["clamp"] = "not reached"
        if verdict == "none" and refine and ob["limit"] < CLAMP_SCAN * Tc:
            hb, followed = observerclamp.continue_in_limit(cart, gains, lp, comp, dt, rate_cutoff_hz, psidot, f, Tc)
            if hb is not None:
                c = dict(stable=True, rate_amplitude=float(hb["x"][1]), damping_added=None, first_harmonic=None,
                         harmonic_balance=True, harmonics=1, observer_clamped=True, found_by="continuation in the limit")
                _from_balance(c, hb)
                cycles.append(c)
                stable.append(c)
                verdict = "cycle"
                observer["clamp"] = "followed from limit 0 to %g N m: the cycle goes on" % ob["limit"]
            elif followed is None:
                observer["clamp"] = "no cycle even with the observer clamped to 0"
            else:
                observer["clamp"] = ("followed from limit 0: the cycle ends at %.3g N m, below the limit %g N m"
                                     % (followed, ob["limit"]))
            observer["clamp_cycle_ends_at"] = followed
        elif verdict == "none":
            observer["clamp"] = ("limit %g N m >= %g x the gimbal friction %.3g N m: the clamp not followed"
                                 % (ob["limit"], CLAMP_SCAN, Tc))
    lc = max(stable, key=lambda c: c["rate_amplitude"]) if verdict == "cycle" else None
    if lc is not None and ob is not None and lc["observer_clamped"] and "found_by" not in lc:
        observer["clamp"] = "reached in the cycle (its describing function, the harmonic balance on both)"
    elif lc is not None and ob is not None and "found_by" in lc:
        observer["clamp"] = "reached in the cycle (followed from limit 0 by harmonic balance)"
    if lc is not None:
        counts = math.radians(lc["alpha_amplitude_deg"]) / (2.0 * math.pi / cart.gimbal_cpr)
        lc["alpha_counts"] = counts
        lc["near_resolution"] = bool(counts < QUANTIZATION_COUNTS)
        from .designcheck import REST_ALPHA_DEG, REST_PHI_DEG
        lc["inside_rest_criterion"] = bool(lc["phi_amplitude_deg"] < REST_PHI_DEG
                                           and lc["alpha_amplitude_deg"] < REST_ALPHA_DEG)
    included = ["corrected linear plant, k5 with N^2 J_m", "back-EMF and viscous damping C_m on the true rate",
                "tilt sensor low-pass %g Hz" % cart.tilt_bandwidth_hz,
                "zero-order hold and rate difference as delays of dt/2 each (Pade), dt = %g s" % dt,
                ("rate filter %g Hz" % rate_cutoff_hz) if rate_cutoff_hz else "no rate filter"]
    if ob is not None:
        included.append("disturbance observer %g Hz (its filter as 1/(1 + %.3g ms s), its model k5 %.4g -> %.4g "
                        "kg m^2 in discrete time, C_m %.4g, H %.4g%s), its limit %g N m as a second nonlinearity"
                        % (ob["hz"], 1e3 * ob["tau"], ob["k5"], ob["k5_eff"], ob["C_m"], ob["H"],
                           "" if ob["model_is_plant"] else ", not the plant's", ob["limit"]))
    included.append("not included: quantization, the wheel's speed loop")
    return dict(method="describing function, 1 + N(A) G(jw) = 0, G: torque at the gimbal axis to alphadot",
                friction=dict(coulomb_Nm=Tc, width_rad_s=wc, max_damping=Tc / wc),
                compensation=comp.as_dict(), compensation_active=comp.enabled, included=included,
                dither_rate_amplitude=None if d is None else float(np.max(np.abs(d))),
                linear_decay_rate=-lin, max_describing_function=float(N.max()),
                verdict=verdict, limit_cycle=lc, cycles=cycles, observer=observer)


# the clamp's cycle is followed (observerclamp.continue_in_limit) only for limits below this many
# times the gimbal friction: above, the cycle ended far below (docs/model.md, analyze: the carts
# measured end at 0.17 to 0.68 times it)
CLAMP_SCAN = 2.0
# a predicted cycle of alpha within this many gimbal counts: the encoders' quantization decides
QUANTIZATION_COUNTS = 10.0


def _from_balance(c, hb):
    c.update(omega=hb["omega"], period=hb["period"], harmonics=hb["harmonics"],
             alpha_amplitude_deg=math.degrees(_half_range(hb["alpha"])),
             phi_amplitude_deg=math.degrees(_half_range(hb["phi"])),
             rate_peak=float(np.max(np.abs(hb["rate"]))))
    if "f_hat" in hb:
        c["observer_peak"] = float(np.max(np.abs(hb["f_hat"])))


def summary_line(pr):
    """One line: the predicted cycle or none."""
    lc = pr["limit_cycle"]
    if pr["verdict"] == "cycle":
        return ("friction limit cycle (describing function): phi +-%.3g deg, alpha +-%.3g deg, period %.3g s%s"
                % (lc["phi_amplitude_deg"], lc["alpha_amplitude_deg"], lc["period"],
                   " (inside the rest criterion)" if lc.get("inside_rest_criterion") else ""))
    if pr["verdict"] == "none":
        return "friction limit cycle (describing function): none"
    if pr["verdict"] == "grows":
        return "friction limit cycle (describing function): none bounded, the motion grows beyond the range scanned"
    return "friction limit cycle (describing function): not analyzed, the linear loop is unstable"
