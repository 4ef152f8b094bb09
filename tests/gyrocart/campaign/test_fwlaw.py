"""gyrocart.model.fwlaw against the firmware's own law: control.c, filter.c, friction.c and
observer.c built for the host as a shared library (ctypes), the same inputs to both, every
output and every filter, compensation and observer state compared bit for bit.
friction_step, friction_restart and observer_step are inline (the tick's): a shim exports
them."""

import ctypes
import os
import random
import subprocess

import pytest

from gyrocart.model import fwlaw

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
I16, U16, I32, U8 = ctypes.c_int16, ctypes.c_uint16, ctypes.c_int32, ctypes.c_uint8
FRIC_FIELDS = ("coulomb", "dither", "slope", "band", "viscous", "ticks", "terms")
OBS_FIELDS = ("lim", "a", "cm", "h", "g", "on")
OBS_STATE = ("f", "ffrac", "m", "mfrac", "u")
SHIM = """#include "logic/friction.h"
int32_t shim_friction_step(const struct fric_config *c, struct fric_state *st, int16_t rate)
{ return friction_step(c, st, rate); }
void shim_friction_restart(struct fric_state *st) { friction_restart(st); }
void shim_observer_step(const struct obs_config *c, struct obs_state *st, uint16_t a, int16_t r,
                        int16_t s, int16_t dr)
{ observer_step(c, st, a, r, s, dr); }
#include "logic/control.h"
unsigned shim_sizeof(int which) { return which ? sizeof(struct ctl_state) : sizeof(struct ctl_config); }
"""


class Gains(ctypes.Structure):
    _fields_ = [("k_alpha", I16), ("c_alpha", I16), ("k_phi", I16), ("k_phidot", I16)]


class ObsConfig(ctypes.Structure):
    _fields_ = [("lim", I32), ("a", U16), ("cm", I16), ("h", I16), ("g", I16), ("on", U8)]


class ObsState(ctypes.Structure):
    _fields_ = [("f", I32), ("ffrac", U16), ("m", I16), ("mfrac", U16), ("u", I16)]


class FricConfig(ctypes.Structure):
    _fields_ = [("coulomb", I32), ("dither", I32), ("slope", U16), ("band", I16), ("viscous", I16),
                ("ticks", U8), ("terms", U8), ("obs", ObsConfig)]


class Config(ctypes.Structure):
    _fields_ = [("g", Gains), ("bias", I32), ("acc_hi", I32),
                ("acc_lo", I32), ("m2", I16), ("duty_max", I16), ("rate_a", U16),
                ("gmotor_sign", ctypes.c_int8), ("fric", FricConfig)]


class Filter(ctypes.Structure):
    _fields_ = [("last", I16), ("y", I16), ("frac", U16)]


class FricState(ctypes.Structure):
    _fields_ = [("n", U8), ("neg", U8), ("obs", ObsState)]


class State(ctypes.Structure):
    _fields_ = [("phi_f", Filter), ("alpha_f", Filter), ("fric", FricState)]


class Input(ctypes.Structure):
    _fields_ = [("phi", I16), ("alpha", I16)]


class Output(ctypes.Structure):
    _fields_ = [("u", I16), ("duty", I16), ("phi_rate", I16), ("alpha_rate", I16),
                ("saturated", ctypes.c_uint8)]


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    d = tmp_path_factory.mktemp("fwlaw")
    so, shim = str(d / "liblaw.so"), d / "shim.c"
    shim.write_text(SHIM)
    logic = os.path.join(ROOT, "firmware", "logic")
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Werror", "-shared", "-fPIC",
                    "-I" + os.path.join(ROOT, "firmware"), os.path.join(logic, "control.c"),
                    os.path.join(logic, "filter.c"), os.path.join(logic, "friction.c"),
                    os.path.join(logic, "observer.c"), str(shim),
                    "-o", so], check=True)
    L = ctypes.CDLL(so)
    # the layouts above are control.h's and friction.h's: a field added there changes the size
    L.friction_configure.argtypes = [ctypes.POINTER(FricConfig)] + [U16] * 4 + [U8]
    L.shim_friction_step.restype = I32
    L.shim_friction_step.argtypes = [ctypes.POINTER(FricConfig), ctypes.POINTER(FricState), I16]
    L.shim_friction_restart.argtypes = [ctypes.POINTER(FricState)]
    L.observer_configure.argtypes = [ctypes.POINTER(ObsConfig), U16, U16, U16, I16, U16]
    L.shim_observer_step.argtypes = [ctypes.POINTER(ObsConfig), ctypes.POINTER(ObsState), U16, I16, I16, I16]
    assert (L.shim_sizeof(0), L.shim_sizeof(1)) == (ctypes.sizeof(Config), ctypes.sizeof(State))
    L.rate_coef.restype = U16
    L.rate_coef.argtypes = [U16, U16]
    L.control_configure.argtypes = [ctypes.POINTER(Config)] + [I16] * 5 + [U16, U16, I16]
    L.control_law.restype = I16
    L.control_law.argtypes = [ctypes.POINTER(Config)] + [I16] * 4 + [ctypes.POINTER(ctypes.c_uint8)]
    L.control_reset.argtypes = [ctypes.POINTER(State), ctypes.POINTER(Input)]
    L.control_tick.argtypes = [ctypes.POINTER(Config), ctypes.POINTER(State), ctypes.POINTER(Input),
                               ctypes.POINTER(Output)]
    return L


def _config(lib, p):
    """control_configure, then friction_configure if p has the compensation (cart_configure)."""
    cfg = Config()
    lib.control_configure(ctypes.byref(cfg), p["k_alpha"], p["c_alpha"], p["k_phi"], p["k_phidot"],
                          p["m2"], p["rate_cutoff"], p["duty_max"], p["gmotor_sign"])
    if "dither" in p:
        lib.friction_configure(ctypes.byref(cfg.fric), *(p[n] for n in fwlaw.FRICTION_PARAMS))
    if "obs_hz" in p:
        lib.observer_configure(ctypes.byref(cfg.fric.obs), *(p[n] for n in fwlaw.OBSERVER_PARAMS))
    return cfg


def _random_observer(rng):
    """The observer's five raw parameters, in range and beyond it (observer_configure's clamps),
    the shipped cart's values among them, or off (obs_hz 0)."""
    u16 = lambda lo, hi: rng.choice([rng.randint(lo, hi), rng.randint(0, 65535), 0, 65535, lo, hi])
    return dict(obs_hz=rng.choice([0, 160, u16(1, 500), rng.randint(1, 500)]),
                obs_k5=rng.choice([7226, u16(0, 32767)]), obs_cm=rng.choice([71, u16(0, 32767)]),
                obs_h=rng.choice([3017, rng.randint(-32768, 32767)]),
                obs_max=rng.choice([2492, u16(0, 12784)]))


def _random_friction(rng):
    """The five raw parameters, in range (param_table.h) and beyond it (friction_configure's
    clamps: every uint16, dither_ticks 0 included), or zero (the term off)."""
    u16 = lambda lo, hi: rng.choice([rng.randint(lo, hi), rng.randint(0, 65535), 0, 65535, lo, hi])
    return dict(ff_coulomb=rng.choice([0, u16(0, 4095), rng.randint(1, 200)]),
                ff_width=u16(128, 8191), ff_viscous=rng.choice([0, u16(0, 32767), rng.randint(1, 2000)]),
                dither=rng.choice([0, u16(0, 12784), 2492]), dither_ticks=rng.randint(0, 255))


def _random_params(rng):
    i16 = lambda: rng.choice([rng.randint(-32768, 32767), rng.randint(-300, 300), -32768, 32767, 0])
    return dict(k_alpha=i16(), c_alpha=i16(), k_phi=i16(), k_phidot=i16(),
                m2=rng.randint(-799, 799), rate_cutoff=rng.randint(0, 1200),
                duty_max=rng.choice([rng.randint(0, 65535), rng.randint(0, 799), 600]),
                gmotor_sign=rng.choice([-1, 0, 1]))


def test_rate_coefficient_every_cutoff(lib):
    for fs in (1000, 997, 50, 1):
        for fc in list(range(0, 1100)) + [65535]:
            assert fwlaw.rate_coef(fc, fs) == lib.rate_coef(fc, fs), (fc, fs)


def test_configuration_and_law_on_random_inputs(lib):
    rng = random.Random(20)
    for _ in range(300):
        p = _random_params(rng)
        cfg = _config(lib, p)
        law = fwlaw.Law.from_params(p)
        assert (law.bias, law.acc_hi, law.acc_lo, law.duty_max, law.rate_a, law.gmotor_sign) == \
            (cfg.bias, cfg.acc_hi, cfg.acc_lo, cfg.duty_max, cfg.rate_a, cfg.gmotor_sign), p
        # control_configure alone: no compensation, the same Friction() as Law's default
        assert tuple(getattr(law.fric, k) for k in FRIC_FIELDS) == tuple(getattr(cfg.fric, k) for k in FRIC_FIELDS)
        sat = ctypes.c_uint8()
        for _ in range(200):
            x = [rng.choice([rng.randint(-32768, 32767), rng.randint(-2000, 2000), -32768, 32767])
                 for _ in range(4)]
            u = lib.control_law(ctypes.byref(cfg), *x, ctypes.byref(sat))
            assert law.law(*x) == (u, sat.value), (p, x)


def test_friction_configuration_on_random_parameters(lib):
    rng = random.Random(22)
    for _ in range(3000):
        f = _random_friction(rng)
        c = FricConfig()
        lib.friction_configure(ctypes.byref(c), *(f[n] for n in fwlaw.FRICTION_PARAMS))
        mine = fwlaw.Friction(*(f[n] for n in fwlaw.FRICTION_PARAMS))
        assert tuple(getattr(mine, k) for k in FRIC_FIELDS) == tuple(getattr(c, k) for k in FRIC_FIELDS), f


def test_observer_configuration_and_steps(lib):
    """observer_configure on random (also out-of-range) parameters, then observer_step on
    rates over the rate filter's whole range (|r|, |s| <= 16129, |dr| <= 32258) and random
    applied outputs: configuration, every state and the estimate equal, restarts included."""
    rng = random.Random(24)
    for case in range(300):
        o = _random_observer(rng)
        c = ObsConfig()
        lib.observer_configure(ctypes.byref(c), *(o[n] for n in fwlaw.OBSERVER_PARAMS))
        mine = fwlaw.Observer(*(o[n] for n in fwlaw.OBSERVER_PARAMS))
        assert tuple(getattr(mine, k) for k in OBS_FIELDS) == tuple(getattr(c, k) for k in OBS_FIELDS), o
        fs, ms = FricState(), fwlaw.ObsState()
        st = fs.obs
        span = rng.choice([16129, 2000, 50])
        for _ in range(300):
            if rng.random() < 0.01:
                lib.shim_friction_restart(ctypes.byref(fs))     # observer_restart through it
                ms.restart()
            st.u = ms.u = rng.randint(-799, 799)
            a = rng.choice([rng.randint(0, 65535), fwlaw.rate_coef(40, 1000)])
            r, s_, dr = rng.randint(-span, span), rng.randint(-span, span), rng.randint(-2 * span, 2 * span)
            lib.shim_observer_step(ctypes.byref(c), ctypes.byref(st), a, r, s_, dr)
            mine.step(ms, a, r, s_, dr)
            assert tuple(getattr(ms, k) for k in OBS_STATE) == tuple(getattr(st, k) for k in OBS_STATE), (o, r)


def test_friction_steps_on_every_rate_band(lib):
    """M_c on rates at and next to the smoothing band's edges and over the int16 range, the
    dither's half periods counted through, restarts at random: values and states equal."""
    rng = random.Random(23)
    for _ in range(200):
        f = _random_friction(rng)
        c = FricConfig()
        lib.friction_configure(ctypes.byref(c), *(f[n] for n in fwlaw.FRICTION_PARAMS))
        mine = fwlaw.Friction(*(f[n] for n in fwlaw.FRICTION_PARAMS))
        st, ms = FricState(), fwlaw.FricState()
        b = c.band
        rates = [b - 1, b, b + 1, -b - 1, -b, -b + 1, 0, 1, -1, 32767, -32768]
        for _ in range(600):
            if rng.random() < 0.01:
                lib.shim_friction_restart(ctypes.byref(st))
                ms.restart()
            r = rng.choice(rates + [rng.randint(-2 * b, 2 * b), rng.randint(-32768, 32767)])
            assert mine.step(ms, r) == lib.shim_friction_step(ctypes.byref(c), ctypes.byref(st), r), (f, r)
            assert (ms.n, ms.neg) == (st.n, st.neg)


def test_ticks_with_their_filter_states(lib):
    """Whole ticks with the compensation (or without it), the dither restarted as cart_tick
    does it after a tick that did not drive the gimbal."""
    rng = random.Random(21)
    for case in range(90):
        p = _random_params(rng)
        if case % 4:
            p.update(_random_friction(rng))
        if case % 3:
            p.update(_random_observer(rng))
        cfg = _config(lib, p)
        st, inp, out = State(), Input(), Output()
        phi, alpha = rng.randint(-32768, 32767), rng.randint(-32768, 32767)
        inp.phi, inp.alpha = phi, alpha
        lib.control_reset(ctypes.byref(st), ctypes.byref(inp))
        ctl = fwlaw.Controller(fwlaw.Law.from_params(p), phi, alpha)
        driven = True
        for _ in range(500):
            # a random walk with jumps beyond the rate clamp and across the int16 wrap
            phi = fwlaw.wrap16(phi + rng.choice([rng.randint(-3, 3), rng.randint(-200, 200)]))
            alpha = fwlaw.wrap16(alpha + rng.choice([rng.randint(-3, 3), rng.randint(-200, 200)]))
            inp.phi, inp.alpha = phi, alpha
            if not driven:
                lib.shim_friction_restart(ctypes.byref(st.fric))
            lib.control_tick(ctypes.byref(cfg), ctypes.byref(st), ctypes.byref(inp), ctypes.byref(out))
            got = ctl.tick(phi, alpha, driven_last=driven)
            assert got == (out.u, out.duty, out.phi_rate, out.alpha_rate, out.saturated), p
            for f, g in ((ctl.phi_f, st.phi_f), (ctl.alpha_f, st.alpha_f)):
                assert (f.last, f.y, f.frac) == (g.last, g.y, g.frac)
            assert (ctl.fric.n, ctl.fric.neg) == (st.fric.n, st.fric.neg)
            assert tuple(getattr(ctl.fric.obs, k) for k in OBS_STATE) == \
                tuple(getattr(st.fric.obs, k) for k in OBS_STATE)
            driven = rng.random() > 0.02


def test_saturation_boundaries_exactly(lib):
    """The accumulator on and next to both saturation limits: k_phi = 128 makes it
    64 phi + bias, which reaches (duty_max + 1) 2^11 and -duty_max 2^11 exactly."""
    for lim in (0, 1, 300, 600, 799):
        for m2 in (-5, 0, 7):
            p = dict(k_alpha=0, c_alpha=0, k_phi=128, k_phidot=0, m2=m2, rate_cutoff=40,
                     duty_max=lim, gmotor_sign=1)
            cfg, law = _config(lib, p), fwlaw.Law.from_params(p)
            sat = ctypes.c_uint8()
            hi = 32 * (lim + 1) - 16 - 32 * m2
            lo = -32 * lim - 16 - 32 * m2
            for phi in list(range(hi - 2, hi + 3)) + list(range(lo - 2, lo + 3)):
                if -32768 <= phi <= 32767:
                    u = lib.control_law(ctypes.byref(cfg), phi, 0, 0, 0, ctypes.byref(sat))
                    assert law.law(phi, 0, 0, 0) == (u, sat.value), (lim, m2, phi)
