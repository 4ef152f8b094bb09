"""The firmware's balance law in its own fixed point, for model runs that must command
what the firmware commands (robustness campaigns' --model-only screening).

The same integer arithmetic as firmware/logic/control.c and filter.h/filter.c, step for
step, in Python ints (which never overflow; every C intermediate is shown to fit its
type in control.c and filter.h, and where the C casts to int16 the value is wrapped the
same way here):

    rate filter  x = 256 * clamp(count - last, +-63)  (int16 wrapping difference)
                 acc = (x - y) * a + frac;  y += acc >> 16;  frac = acc & 0xFFFF
    law          pos  = k_phi * phi - k_alpha * alpha                  (Q12 duty)
                 rate = k_phidot * phi_rate - c_alpha * alpha_rate     (Q14 duty)
                 acc  = (pos >> 1) + (rate >> 3) + bias                (Q11 duty)
                 acc += M_c                                            (tick only)
                 saturate on acc, else u = acc >> 11 (floor; bias holds the half step)
    M_c          friction.h's compensation on the filtered gimbal rate r (Q11 duty):
                 +-dither (s = +1 for dither_ticks ticks, then -1, ...)
                 + coulomb if r >= band, - coulomb if r <= -band, else r * slope
                 + (viscous * r) >> 3
    observer     observer.h's disturbance observer (run before the law, its f^ added):
                 m += (16 u_prev - m) A with its residue (A = the rate filter's a)
                 e = h s - cm r + 256 m - f                            (Q12 duty)
                 f += a e / 2^16 with its residue; f -= g (r - r_prev); clamp +-lim
                 acc += f >> 1; after the clamp u_prev = u

The dither's tick count restarts (s = +1 on the next tick), and the observer from zero, on
control_reset and, as cart.c applies it, before every tick that follows a tick in which the
gimbal was not driven: Controller.tick(..., driven_last=False).

tests/gyrocart/campaign/test_fwlaw.py compiles control.c, filter.c, friction.c and
observer.c for the host and compares every output and state with this module on random
inputs, bit for bit.
"""

RATE_Q = 8
RATE_DIFF_MAX = 63
KPOS_Q, KRATE_Q, ACC_Q = 12, 6, 11
DUTY_TOP = 799                  # Timer1 TOP: duty steps are 1/(TOP + 1) of the period
_MASK32 = 0xFFFFFFFF
_Q30_ONE = 1 << 30
_TWO_PI_Q28 = 1686629713
_COEF_K = 10
# friction.h
FRIC_COULOMB_MAX, FRIC_DITHER_MAX = 4095, 12784
FRIC_WIDTH_MIN, FRIC_WIDTH_MAX = 128, 8191
FRICTION_PARAMS = ("ff_coulomb", "ff_width", "ff_viscous", "dither", "dither_ticks")
# observer.h
OBSERVER_PARAMS = ("obs_hz", "obs_k5", "obs_cm", "obs_h", "obs_max")
OBS_HZ_MAX, OBS_MAX_MAX, OBS_G_MAX = 500, 12784, 12055
CONTROL_HZ = 1000               # config.h: the observer's coefficients are for this rate


def wrap16(x):
    """x modulo 2^16 as a signed 16-bit value (a C cast to int16_t)."""
    return ((x + 0x8000) & 0xFFFF) - 0x8000


def rate_coef(cutoff_hz, rate_hz):
    """a = 1 - exp(-2 pi fc / fs) in Q16, by filter.c's integer doubling (not exp())."""
    if cutoff_hz == 0 or rate_hz == 0:
        return 0
    if cutoff_hz > rate_hz:
        return 65535
    w_q28 = ((_TWO_PI_Q28 // rate_hz) * cutoff_hz) & _MASK32
    v = w_q28 >> (_COEF_K - 2)
    v2 = (v * v) >> 30
    v3 = (v2 * v) >> 30
    b = (v - v2 // 2 + v3 // 6) & _MASK32
    for _ in range(_COEF_K):
        b = ((b * ((2 * _Q30_ONE - b) & _MASK32)) >> 30) & _MASK32
    a = (b + (1 << 13)) >> 14
    return min(a, 65535)


class RateFilter:
    """struct rate_filter: rate_reset / rate_step."""

    __slots__ = ("last", "y", "frac")

    def __init__(self, now=0):
        self.reset(now)

    def reset(self, now):
        self.last, self.y, self.frac = wrap16(now), 0, 0

    def step(self, a, now):
        now = wrap16(now)
        d = wrap16(now - self.last)
        self.last = now
        if d > RATE_DIFF_MAX:
            d = RATE_DIFF_MAX
        elif d < -RATE_DIFF_MAX:
            d = -RATE_DIFF_MAX
        e = wrap16(d * 256 - self.y)
        acc = e * a + self.frac
        self.y = wrap16(self.y + (acc >> 16))
        self.frac = acc & 0xFFFF
        return self.y


class Friction:
    """struct fric_config from the raw parameters (friction_configure: uint16 arguments,
    dither_ticks uint8, each clamped as there)."""

    __slots__ = ("coulomb", "dither", "slope", "band", "viscous", "ticks", "terms")

    def __init__(self, ff_coulomb=0, ff_width=1, ff_viscous=0, dither=0, dither_ticks=1):
        ff_coulomb, ff_width, ff_viscous, dither = (v & 0xFFFF for v in (ff_coulomb, ff_width, ff_viscous,
                                                                         dither))
        dither_ticks &= 0xFF
        mag = min(ff_coulomb, FRIC_COULOMB_MAX)
        w = min(max(ff_width, FRIC_WIDTH_MIN), FRIC_WIDTH_MAX)
        self.coulomb = mag * 128                          # Q4 -> Q11
        self.dither = min(dither, FRIC_DITHER_MAX) * 128
        self.band = (w + 15) // 16
        self.slope = (mag * 2048 + w // 2) // w
        self.viscous = min(ff_viscous, 32767)
        self.ticks = dither_ticks or 1
        self.terms = (1 if mag else 0) | (2 if self.viscous else 0)

    def step(self, st, rate):
        """friction_step: M_c (Q11 duty) for the filtered gimbal rate; advances st (FricState)."""
        m = -self.dither if st.neg else self.dither
        st.n += 1
        if st.n >= self.ticks:
            st.n = 0
            st.neg ^= 1
        if self.terms & 1:
            if rate >= self.band:
                m += self.coulomb
            elif rate <= -self.band:
                m -= self.coulomb
            else:
                m += rate * self.slope
        if self.terms & 2:
            m += (self.viscous * rate) >> 3
        return m


class Observer:
    """struct obs_config from the raw parameters (observer_configure: uint16 arguments,
    obs_h int16, each clamped as there)."""

    __slots__ = ("lim", "a", "cm", "h", "g", "on")

    def __init__(self, obs_hz=0, obs_k5=0, obs_cm=0, obs_h=0, obs_max=0):
        hz = min(obs_hz & 0xFFFF, OBS_HZ_MAX)
        k5 = min(obs_k5 & 0xFFFF, 32767)
        self.on = 1 if hz else 0
        self.a = rate_coef(hz, CONTROL_HZ)
        self.cm = min(obs_cm & 0xFFFF, 32767)
        self.h = wrap16(obs_h)
        self.lim = min(obs_max & 0xFFFF, OBS_MAX_MAX) * 256        # Q4 -> Q12
        ka = (k5 * (65536 - self.a)) >> 16                          # Q4
        w = ((_TWO_PI_Q28 // CONTROL_HZ) * hz) >> 14                # Q14
        self.g = min((ka * w + 8192) >> 14, OBS_G_MAX)              # Q4

    def step(self, st, rate_a, r, s, dr):
        """observer_step: the new f^ (Q12) into st (ObsState) for the filtered rates r, s and
        the rate's step dr (counts/tick Q8)."""
        em = wrap16(wrap16(st.u * 16) - st.m)
        am = em * rate_a + st.mfrac
        st.m = wrap16(st.m + (am >> 16))
        st.mfrac = am & 0xFFFF
        e = self.h * s - self.cm * r + st.m * 256 - st.f
        lo = (e & 0xFFFF) * self.a + st.ffrac
        f = st.f + (e >> 16) * self.a + (lo >> 16) - self.g * dr
        st.ffrac = lo & 0xFFFF
        if f > self.lim:
            f, st.ffrac = self.lim, 0
        elif f < -self.lim:
            f, st.ffrac = -self.lim, 0
        st.f = f


class ObsState:
    """struct obs_state: f^ (Q12) and its residue, m (Q4) and its residue, the last u."""

    __slots__ = ("f", "ffrac", "m", "mfrac", "u")

    def __init__(self):
        self.ffrac = self.mfrac = 0
        self.restart()

    def restart(self):
        """observer_restart: f^, m and u zeroed, the residues kept."""
        self.f = self.m = self.u = 0


class FricState:
    """struct fric_state: the ticks done in this half period, the sign (neg: s = -1), and the
    observer's state."""

    __slots__ = ("n", "neg", "obs")

    def __init__(self):
        self.obs = ObsState()
        self.restart()

    def restart(self):
        """friction_restart: the next step gives s = +1, the observer starts from zero."""
        self.n, self.neg = 0, 0
        self.obs.restart()



class Law:
    """struct ctl_config from the parameters' raw values (control_configure, then
    friction_configure and observer_configure as cart_configure calls them if `friction`,
    `observer` are given)."""

    def __init__(self, k_alpha, c_alpha, k_phi, k_phidot=0, m2=0, rate_cutoff=40, duty_max=600,
                 gmotor_sign=1, control_hz=1000, friction=None, observer=None):
        self.k_alpha, self.c_alpha = wrap16(k_alpha), wrap16(c_alpha)
        self.k_phi, self.k_phidot = wrap16(k_phi), wrap16(k_phidot)
        self.m2 = wrap16(m2)
        lim = DUTY_TOP if (duty_max & 0xFFFF) > DUTY_TOP else duty_max & 0xFFFF
        self.duty_max = lim
        self.bias = self.m2 * (1 << ACC_Q) + (1 << (ACC_Q - 1))
        self.acc_hi = (lim + 1) * (1 << ACC_Q)
        self.acc_lo = -lim * (1 << ACC_Q)
        self.rate_a = rate_coef((rate_cutoff & 0xFFFF) or 1, control_hz)
        self.gmotor_sign = -1 if wrap16(gmotor_sign) < 0 else 1
        self.fric = Friction() if friction is None else friction
        self.obs = Observer() if observer is None else observer

    @classmethod
    def from_params(cls, params, control_hz=1000):
        """From {wire name: raw} (the firmware's parameter names, param_table.h).  The
        compensation is that of the five parameters ff_coulomb .. dither_ticks if all are
        given (pass the firmware's defaults for the ones a scenario leaves out), else none; the observer likewise from obs_hz .. obs_max."""
        fric = Friction(*(params[n] for n in FRICTION_PARAMS)) if all(n in params for n in FRICTION_PARAMS) \
            else None
        obs = Observer(*(params[n] for n in OBSERVER_PARAMS)) if all(n in params for n in OBSERVER_PARAMS) \
            else None
        return cls(params["k_alpha"], params["c_alpha"], params["k_phi"], params.get("k_phidot", 0),
                   params.get("m2", 0), params.get("rate_cutoff", 40), params.get("duty_max", 600),
                   params.get("gmotor_sign", 1), control_hz, fric, obs)

    def accumulate(self, phi, alpha, phi_rate, alpha_rate):
        """The Q11 accumulator before the saturation."""
        pos = self.k_phi * phi - self.k_alpha * alpha
        rate = self.k_phidot * phi_rate - self.c_alpha * alpha_rate
        return (pos >> 1) + (rate >> 3) + self.bias

    def saturate(self, a):
        """(u, saturated) from the accumulator."""
        if a >= self.acc_hi:
            return self.duty_max, 1
        if a < self.acc_lo:
            return -self.duty_max, 1
        return a >> ACC_Q, 0

    def law(self, phi, alpha, phi_rate, alpha_rate):
        """control_law: (u, saturated) for int16 angles (counts) and rates (counts/tick Q8),
        without the compensation (as control_law)."""
        return self.saturate(self.accumulate(wrap16(phi), wrap16(alpha), wrap16(phi_rate),
                                             wrap16(alpha_rate)))


class Controller:
    """struct ctl_state with a Law: control_reset / control_tick."""

    def __init__(self, law, phi=0, alpha=0):
        self.law = law
        self.phi_f, self.alpha_f = RateFilter(phi), RateFilter(alpha)
        self.fric = FricState()

    def reset(self, phi, alpha):
        """control_reset: the filters, the dither and the observer (its residues kept)."""
        self.phi_f.reset(phi)
        self.alpha_f.reset(alpha)
        self.fric.restart()

    def tick(self, phi, alpha, driven_last=True):
        """(u, duty, phi_rate, alpha_rate, saturated) as struct ctl_output.  driven_last:
        whether the previous tick drove the gimbal; if not, the dither and the observer
        restart first (cart_tick's rule)."""
        lw = self.law
        if not driven_last:
            self.fric.restart()
        phi, alpha = wrap16(phi), wrap16(alpha)
        pr = self.phi_f.step(lw.rate_a, phi)
        r0 = self.alpha_f.y
        ar = self.alpha_f.step(lw.rate_a, alpha)
        if lw.obs.on:
            lw.obs.step(self.fric.obs, lw.rate_a, ar, pr, wrap16(ar - r0))
        a = lw.accumulate(phi, alpha, pr, ar) + lw.fric.step(self.fric, ar)
        if lw.obs.on:
            a += self.fric.obs.f >> 1
        u, sat = lw.saturate(a)
        self.fric.obs.u = u
        return u, (-u if lw.gmotor_sign < 0 else u), pr, ar, sat
