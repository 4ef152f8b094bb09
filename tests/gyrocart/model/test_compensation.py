"""The friction compensation's SI model (gyrocart.model.compensation) and its use in closedloop."""

import math

import numpy as np
import pytest

from gyrocart.model import closedloop
from gyrocart.model.cart import load_cart
from gyrocart.model.compensation import Compensation
from gyrocart.model.design import lqr
from gyrocart.model.gains import Gains


def test_torque_known_answers():
    c = Compensation(coulomb=0.02, width=0.05, viscous=0.001, dither=0.1, dither_ticks=3)
    # smoothed sign: linear inside the width, +-1 outside; dither +, +, +, -, -, -, +
    assert c.torque(0.025, 0) == pytest.approx(0.01 + 0.000025 + 0.1)
    assert c.torque(-1.0, 2) == pytest.approx(-0.02 - 0.001 + 0.1)
    assert c.torque(0.0, 3) == pytest.approx(-0.1)
    assert c.torque(0.0, 5) == pytest.approx(-0.1)
    assert c.torque(0.0, 6) == pytest.approx(0.1)
    assert [c.dither_sign(k) for k in range(7)] == [1, 1, 1, -1, -1, -1, 1]


def test_none_is_inactive_and_bad_values_refused():
    assert not Compensation().active
    assert Compensation(dither=0.1).active
    for bad in (dict(width=0.0), dict(dither_ticks=0), dict(dither_ticks=1.5), dict(coulomb=-1.0)):
        with pytest.raises(ValueError):
            Compensation(**bad)


def test_closedloop_dither_brings_the_shipped_cart_to_rest():
    """With gains whose slow pole is fast enough (alpha weighted at 10 deg), the gimbal's
    Coulomb friction alone leaves a cycle of tenths of a degree in phi; the dither removes it.
    Both runs use the quantized sensors and the firmware's 40 Hz rate filter."""
    cart = load_cart(None)
    G = Gains(**lqr(cart, dict(alpha=math.radians(10)))["gains"])
    x0 = [math.radians(2.0), math.radians(25.0), 0.0, 0.0]
    out = {}
    for name, comp in (("off", None), ("dither", Compensation(dither=0.2, dither_ticks=10))):
        r = closedloop.run(cart, G, x0, 8.0, sensors=True, comp=comp, rate_cutoff_hz=40)
        late = r["t"] >= 3.0
        out[name] = np.degrees(np.nanmax(np.abs(r["X"][late, :2]), axis=0))
    assert out["off"][0] > 0.3 and out["off"][1] > 1.0      # the cycle
    assert out["dither"][0] < 0.1 and out["dither"][1] < 1.0  # at rest


def test_options_make_a_compensation_only_when_given():
    import argparse

    from gyrocart.model.comp_args import add_compensation_options, compensation_from
    p = argparse.ArgumentParser()
    add_compensation_options(p)
    assert compensation_from(p.parse_args([])) is None
    c = compensation_from(p.parse_args(["--dither", "0.2", "--dither-ticks", "5", "--ff-coulomb", "0.02"]))
    assert c == Compensation(coulomb=0.02, dither=0.2, dither_ticks=5)
    for bad in (["--dither", "-1"], ["--dither-ticks", "0"], ["--ff-width", "0"], ["--dither", "nan"]):
        with pytest.raises(SystemExit):
            p.parse_args(bad)


def test_observer_is_the_friction_studys_observer():
    """Compensation(observer_hz) in closedloop.run is the friction study's measured observer
    (q-form, f^ = q - g alphadot), written for f^: with a limit that never binds the two
    trajectories agree to rounding (which the stick-slip plant amplifies about 100-fold
    per 0.6 s, so the first 1.5 s are compared); with the shipped limit it still rests at twice the
    friction (the study's result), and observer_hz 0 is no observer at all."""
    import math

    import numpy as np

    from gyrocart.model import closedloop, friction_study as fs
    from gyrocart.model.cart import load_cart
    from gyrocart.model.compensation import Compensation

    cart = fs.plant(load_cart(None), 2.0)
    kw = dict(sensors=True, rate_cutoff_hz=fs.RATE_CUTOFF_HZ, wheel_gain=0.05, phi_limit=math.radians(60))
    study = fs.run(cart, fs.GAINS, fs.Observer(load_cart(None), 160.0), duration=1.5)
    mine = closedloop.run(cart, fs.GAINS, fs.X0, 1.5, comp=Compensation(observer_hz=160, observer_max=1e9), **kw)
    assert np.max(np.abs(study["X"] - mine["X"])) < 1e-11
    r = fs.run(cart, fs.GAINS, None, duration=fs.DURATION)
    assert not fs.measure(r)["rest"]
    r = closedloop.run(cart, fs.GAINS, fs.X0, fs.DURATION, comp=Compensation(observer_hz=160), **kw)
    m = fs.measure(r)
    assert m["rest"] and m["rms_duty"] < 0.05, m
    off = closedloop.run(cart, fs.GAINS, fs.X0, 2.0, comp=Compensation(observer_hz=0), **kw)
    none = closedloop.run(cart, fs.GAINS, fs.X0, 2.0, **kw)
    assert np.array_equal(off["X"], none["X"], equal_nan=True)
