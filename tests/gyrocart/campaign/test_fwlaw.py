"""gyrocart.model.fwlaw against the firmware's own law: control.c and filter.c built for
the host as a shared library (ctypes), the same inputs to both, every output and every
filter state compared bit for bit."""

import ctypes
import os
import random
import subprocess

import pytest

from gyrocart.model import fwlaw

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
I16, U16 = ctypes.c_int16, ctypes.c_uint16


class Gains(ctypes.Structure):
    _fields_ = [("k_alpha", I16), ("c_alpha", I16), ("k_phi", I16), ("k_phidot", I16)]


class Config(ctypes.Structure):
    _fields_ = [("g", Gains), ("bias", ctypes.c_int32), ("acc_hi", ctypes.c_int32),
                ("acc_lo", ctypes.c_int32), ("m2", I16), ("duty_max", I16), ("rate_a", U16),
                ("gmotor_sign", ctypes.c_int8)]


class Filter(ctypes.Structure):
    _fields_ = [("last", I16), ("y", I16), ("frac", U16)]


class State(ctypes.Structure):
    _fields_ = [("phi_f", Filter), ("alpha_f", Filter)]


class Input(ctypes.Structure):
    _fields_ = [("phi", I16), ("alpha", I16)]


class Output(ctypes.Structure):
    _fields_ = [("u", I16), ("duty", I16), ("phi_rate", I16), ("alpha_rate", I16),
                ("saturated", ctypes.c_uint8)]


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    so = str(tmp_path_factory.mktemp("fwlaw") / "liblaw.so")
    logic = os.path.join(ROOT, "firmware", "logic")
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Werror", "-shared", "-fPIC",
                    "-I" + os.path.join(ROOT, "firmware"), os.path.join(logic, "control.c"),
                    os.path.join(logic, "filter.c"), "-o", so], check=True)
    L = ctypes.CDLL(so)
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
    cfg = Config()
    lib.control_configure(ctypes.byref(cfg), p["k_alpha"], p["c_alpha"], p["k_phi"], p["k_phidot"],
                          p["m2"], p["rate_cutoff"], p["duty_max"], p["gmotor_sign"])
    return cfg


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
        sat = ctypes.c_uint8()
        for _ in range(200):
            x = [rng.choice([rng.randint(-32768, 32767), rng.randint(-2000, 2000), -32768, 32767])
                 for _ in range(4)]
            u = lib.control_law(ctypes.byref(cfg), *x, ctypes.byref(sat))
            assert law.law(*x) == (u, sat.value), (p, x)


def test_ticks_with_their_filter_states(lib):
    rng = random.Random(21)
    for _ in range(40):
        p = _random_params(rng)
        cfg = _config(lib, p)
        st, inp, out = State(), Input(), Output()
        phi, alpha = rng.randint(-32768, 32767), rng.randint(-32768, 32767)
        inp.phi, inp.alpha = phi, alpha
        lib.control_reset(ctypes.byref(st), ctypes.byref(inp))
        ctl = fwlaw.Controller(fwlaw.Law.from_params(p), phi, alpha)
        for _ in range(500):
            # a random walk with jumps beyond the rate clamp and across the int16 wrap
            phi = fwlaw.wrap16(phi + rng.choice([rng.randint(-3, 3), rng.randint(-200, 200)]))
            alpha = fwlaw.wrap16(alpha + rng.choice([rng.randint(-3, 3), rng.randint(-200, 200)]))
            inp.phi, inp.alpha = phi, alpha
            lib.control_tick(ctypes.byref(cfg), ctypes.byref(st), ctypes.byref(inp), ctypes.byref(out))
            got = ctl.tick(phi, alpha)
            assert got == (out.u, out.duty, out.phi_rate, out.alpha_rate, out.saturated), p
            for f, g in ((ctl.phi_f, st.phi_f), (ctl.alpha_f, st.alpha_f)):
                assert (f.last, f.y, f.frac) == (g.last, g.y, g.frac)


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
