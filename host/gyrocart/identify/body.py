"""Experiment (c), the body: its roll inertia J and the gravity term k7 g, from M_2 steps
while the cart balances.

Linearized about upright (docs/model.md), with the gimbal torque M_u:
    J phi'' = k7 g phi - H alpha'          k5 alpha'' = M_u + H phi'
With the cart held, phi'' = 0 and neither J nor k7 g shows.  A supported release with the
flywheel stopped shows k7 g / J only (no torque of known size acts on the body).  While
the cart balances, a step of the law's trim M_2 moves the gimbal to a new equilibrium
(alpha = M_2 / K_alpha); on the way the body answers the gimbal's rate: slowly (the
quasi-static lean phi = H alpha' / (k7 g)) and at the nutation frequency H / sqrt(J k5).
With H = I_G33 Omega (I_G33 from the flywheel experiment, Omega from the tachometer) and
k5 and the gimbal motor from the gimbal experiment, both J and k7 g follow absolutely.
Not d1, m_B, I_B11 apart: J = k9 + k4 and k7 are what the equations hold, so the file gets
d1 from k7 (m_B, d2 and the cage's and wheel's masses at their priors) and I_B11 from J
(k4 and k8 at the prior and the new d1): mapping.py.

The fit is open loop: the project's Plant, the cart free (no hand), is simulated over the
duty the firmware gave the gimbal's bridge each tick (the capture's gimbal_duty: the law's
output with M_2 and the friction compensation, whatever compensation runs), one tick late
(gimbal.DELAY), from a fitted initial state (phi, phi', alpha, alpha') per segment, and
compared with the recorded tilt and gimbal counts.  The controller is not modelled: what
it did is in the recorded duty.  Open loop the upright body is unstable only through the
gimbal's damping (the gyroscope holds it otherwise: 0.5 /s on the shipped cart), so a
segment of a few hundred ticks is simulated from its start without trouble.

The flywheel is driven by its recorded duty too (the speed loop's: with the gimbal away
from centre, sin(alpha) of the wheel motor's torque acts on the roll, and the loop's duty
jumps with its speed measurement's resolution; holding the speed or the duty constant
instead biases J by a few tenths of a per cent), and its tachometer count is fitted with the
angles (it fixes the speed, so H).  Nuisances: per segment the initial state (phi, phi',
alpha, alpha', Omega); for all, the tilt count at which the body is upright (the tilt
encoder's zero against gravity), and the duties' lag within the tick.  That lag (the
sensors are read at the tick's entry, a duty reaches the bridge a little after the next
one's: the interrupt's latency, the PWM period it waits for) is not known to better than
a few hundredths of a tick, and J depends on it steeply (the gimbal's torque against the
nutation's phase: about -4 % per tick on the shipped cart): fitted, its uncertainty goes
into J's, as it must (fixed at 0, J came out 0.1-0.2 % high in the HIL at 3-5 sigma).  The gimbal count's zero is
taken as the gimbal's centre (it enters only through cos alpha).
"""

import math

import numpy as np

from ..model.plant import Plant
from ..model.sensors import TWO_PI
from .fitting import fit
from .gimbal import DELAY
from .pwm import duty_fraction

NAMES = ("J", "k7g")
N_STATE = 5              # nuisances per segment: phi, phi', alpha, alpha', Omega at its start
G = 2                    # global nuisances: the tilt count at upright, the duties' lag within a tick
LAG0 = 0.05              # its starting value (ticks)
MAX_LAG = 0.5            # |lag| below this (fitted through a tanh: a whole tick more is DELAY's)


def _lag(u):
    return MAX_LAG * float(np.tanh(u))
DT = 1e-3
RATE_TICKS = 10          # the initial rates are fitted in counts per RATE_TICKS ticks (scaling)
START_RECORDS = 12       # records over which the starting point's initial state is estimated


def body_values(cart):
    """The prior values of the fitted quantities: J = k9 + k4 (kg m^2), k7 g (N m/rad)."""
    return {"J": cart.k["J"], "k7g": cart.k["k7"] * cart.g}


def body_fields(cart, v):
    """(I_B11, d1) that give J and k7 g with every other value of the cart at its own."""
    m_cg = cart.m_C + cart.m_G
    k7 = v["k7g"] / cart.g
    d1 = (k7 - cart.d2 * m_cg) / cart.m_B
    k8 = d1 ** 2 * cart.m_B + cart.d2 ** 2 * m_cg
    k9 = v["J"] - cart.k["k4"]
    I_B11 = k9 - k8 - cart.I_L11 - (cart.y_l ** 2 + cart.z_l ** 2) * cart.m_L
    return I_B11, d1


def with_body(cart, v):
    I_B11, d1 = body_fields(cart, v)
    return cart.with_(I_B11=I_B11, d1=d1)


def edges_per_rev(cart):
    return cart.tach_cpr // 4


def simulate(cart, seg, state, delay=DELAY, lag=0.0):
    """(tilt, alpha, wheel angle) in rad at each record of the segment from record `delay`
    on (the duties that drive the first step are then recorded ones), the cart free from
    `state` (phi, phidot, alpha, alphadot, Omega) at that record, both bridges driven by
    their recorded duties `delay` ticks late and `lag` of a tick more (the first `lag` of
    each tick still at the duty before; a negative lag: the last of it already at the next
    duty; a wheel duty of 0: the bridge coasts)."""
    phi0, phid0, a0, ad0, Om0 = state
    lag = min(max(float(lag), -0.999), 0.999)
    p = Plant(cart, phi=phi0, alpha=a0, phidot=phid0, alphadot=ad0, Omega=Om0)
    p.tilt = phi0 - phid0 / (TWO_PI * cart.tilt_bandwidth_hz)    # the sensor filter in its steady lag
    d = duty_fraction(seg["gimbal_duty"])
    w = duty_fraction(seg["wheel_duty"])
    n = d.size - delay
    tilt, alpha, theta = np.empty(n), np.empty(n), np.empty(n)
    step = p.step
    for k in range(n):
        tilt[k], alpha[k], theta[k] = p.tilt, p.alpha, p.theta
        if lag > 0.0:
            j = max(k - 1, 0)
            step(lag * DT, d[j], False, w[j], w[j] == 0.0)
            step((1.0 - lag) * DT, d[k], False, w[k], w[k] == 0.0)
        elif lag < 0.0:             # (a duty ahead of the tick: smooth through 0 for the fit)
            j = min(k + 1, d.size - 1)
            step((1.0 + lag) * DT, d[k], False, w[k], w[k] == 0.0)
            step(-lag * DT, d[j], False, w[j], w[j] == 0.0)
        else:
            step(DT, d[k], False, w[k], w[k] == 0.0)
    return tilt, alpha, theta


def _scales(cart):
    return cart.tilt_cpr / TWO_PI, cart.gimbal_cpr / TWO_PI, edges_per_rev(cart) / TWO_PI


def _slope(y, n=START_RECORDS):
    y = np.asarray(y[:n], dtype=float)
    x = np.arange(y.size)
    s, c = np.polyfit(x, y, 1)
    return float(c), float(s)


def start_state(phi, alpha, count, phi_zero):
    """Nuisance start values of a segment (counts, counts per RATE_TICKS ticks): lines
    through its first records (the tachometer's over all of them).  phi_zero: the tilt
    count at upright."""
    p0, ps = _slope(phi)
    a0, as_ = _slope(alpha)
    _, ws = _slope(count, count.size)
    return [p0 - phi_zero, ps * RATE_TICKS, a0, as_ * RATE_TICKS, ws * RATE_TICKS]


def _state(cart, nu):
    sp, sa, sw = _scales(cart)
    r = RATE_TICKS * DT
    return (nu[0] / sp, nu[1] / sp / r, nu[2] / sa, nu[3] / sa / r, nu[4] / sw / r)


def _measured(segments, delay):
    return [(np.asarray(s["phi"], dtype=float)[delay:], np.asarray(s["alpha"], dtype=float)[delay:],
             np.asarray(s["wheel_count"], dtype=float)[delay:]) for s in segments]


def fit_body(prior, segments, names=NAMES, delay=DELAY):
    """Fit J and k7 g to recorded segments [dict(phi, alpha, gimbal_duty, wheel_duty,
    wheel_count)] (counts and PWM steps per tick, the cart balancing).  Nuisances: the
    tilt count at upright (one), and per segment its initial state; each segment's
    tachometer offset is profiled out.  Returns a FitResult with .states (per segment,
    SI), .phi_zero (counts) and .lag (ticks)."""
    priors = body_values(prior)
    meas = _measured(segments, delay)
    phi_zero = float(np.median(np.concatenate([m[0] for m in meas])))
    nu0 = [phi_zero, float(np.arctanh(LAG0 / MAX_LAG))] + [x for m in meas for x in start_state(m[0], m[1], m[2], phi_zero)]
    S = len(segments)

    def residuals(v, nu):
        cart = with_body(prior, dict(priors, **v))
        sp, sa, sw = _scales(cart)
        out = []
        for i, s in enumerate(segments):
            tilt, alpha, theta = simulate(cart, s, _state(cart, nu[G + N_STATE * i:G + N_STATE * (i + 1)]),
                                          delay, _lag(nu[1]))
            out.append(tilt * sp + nu[0] - meas[i][0])
            out.append(alpha * sa - meas[i][1])
            rw = theta * sw - meas[i][2]
            out.append(rw - rw.mean())          # the count's offset, profiled out
        return np.concatenate(out)

    # which residuals each parameter moves: J, k7 g and the tilt's zero all of them, a
    # segment's initial state its own (the finite differences then go in groups)
    sizes = [3 * m[0].size for m in meas]
    n = sum(sizes)
    m = len(names)
    sparsity = np.zeros((n, m + G + N_STATE * S), dtype=bool)
    sparsity[:, :m + G] = True
    row = 0
    for i, k in enumerate(sizes):
        sparsity[row:row + k, m + G + N_STATE * i:m + G + N_STATE * (i + 1)] = True
        row += k
    # one recording per step (its initial state is local to it): the tilt's records in
    # time, then the gimbal's, then the tachometer's
    segs = np.concatenate([np.full(k, i) for i, k in enumerate(sizes)])
    res = fit(residuals, names, priors, n_nuisance=G + N_STATE * S, nuisance0=nu0, segments=segs,
              jac_sparsity=sparsity, profiled=S)
    cart = with_body(prior, res.values)
    res.phi_zero = float(res.nuisance[0])
    res.lag = _lag(res.nuisance[1])
    res.states = [_state(cart, res.nuisance[G + N_STATE * i:G + N_STATE * (i + 1)]) for i in range(S)]
    return res


def fitted_curves(prior, segments, result, delay=DELAY):
    """[((tilt model, tilt measured), (alpha model, alpha measured))] per segment, counts."""
    cart = with_body(prior, dict(body_values(prior), **result.values))
    sp, sa, _ = _scales(cart)
    out = []
    for s, st, m in zip(segments, result.states, _measured(segments, delay)):
        tilt, alpha, _ = simulate(cart, s, st, delay, result.lag)
        out.append(((tilt * sp + result.phi_zero, m[0]), (alpha * sa, m[1])))
    return out
