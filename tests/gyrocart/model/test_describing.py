"""The friction limit cycle `model analyze` predicts (gyrocart.model.describing), checked
against the nonlinear plant with quantized sensors and the firmware's 40 Hz rate filter."""

import dataclasses
import json
import math

import numpy as np
import pytest

from gyrocart.cli import main
from gyrocart.model import closedloop
from gyrocart.model.cart import load_cart
from gyrocart.model.compensation import Compensation
from gyrocart.model.describing import predict
from gyrocart.model.gains import Gains

SHIPPED = Gains(-0.1434, 0.0558, 3.1765)           # the shipped defaults
NEW = Gains(-0.31145, 0.048773, 2.90987)           # LQR with alpha at 10 deg (docs/friction.md)
X0 = [math.radians(2.0), math.radians(25.0), 0.0, 0.0]
TOLERANCE = 0.25


def cart(tau_c=1.0, omega_c=None, **body):
    """The shipped cart with the gimbal's Coulomb friction scaled, its width set, inertias changed."""
    c = load_cart(None)
    gm = c.gimbal_motor
    gm = dataclasses.replace(gm, tau_c=gm.tau_c * tau_c, omega_c=gm.omega_c if omega_c is None else omega_c)
    return c.with_(gimbal_motor=gm, **body)


def measured(c, G, comp=None, duration=20.0, start=5.0):
    """(phi, alpha half ranges in deg, period in s) of the plant's motion from `start` on."""
    r = closedloop.run(c, G, X0, duration, sensors=True, rate_cutoff_hz=40, comp=comp)
    assert r["fell"] is None
    late = r["t"] >= start
    X = np.degrees(r["X"][late])
    half = 0.5 * (X.max(axis=0) - X.min(axis=0))
    a = X[:, 1] - 0.5 * (X[:, 1].max() + X[:, 1].min())
    up = np.nonzero((a[:-1] < 0) & (a[1:] >= 0))[0]
    period = float(np.mean(np.diff(r["t"][late][up]))) if len(up) >= 2 else math.nan
    return half[0], half[1], period


CASES = {
    "shipped cart, shipped gains": (dict(), SHIPPED),
    "shipped cart, new gains": (dict(), NEW),
    "friction 0.5x": (dict(tau_c=0.5), NEW),
    "friction 2x": (dict(tau_c=2.0), NEW),
    "sharp friction (omega_c 0.03)": (dict(omega_c=0.03), SHIPPED),
    "roll inertia 1.5x": (dict(I_B11=0.018), NEW),
    "cage inertia 2x, friction 1.5x": (dict(I_C22=1.4e-3, tau_c=1.5), SHIPPED),
}


@pytest.mark.parametrize("name", list(CASES))
def test_prediction_matches_the_plant(name):
    body, G = CASES[name]
    c = cart(**body)
    pr = predict(c, G)
    assert pr["verdict"] == "cycle"
    lc = pr["limit_cycle"]
    phi, alpha, period = measured(c, G)
    for what, p, m in (("phi", lc["phi_amplitude_deg"], phi), ("alpha", lc["alpha_amplitude_deg"], alpha),
                       ("period", lc["period"], period)):
        assert abs(p - m) <= TOLERANCE * m, "%s: %s predicted %.4g, plant %.4g" % (name, what, p, m)


def rests(c, G, comp=None):
    """The rest criterion: from 3 s on |phi| < 0.1 deg and |alpha| < 1 deg."""
    r = closedloop.run(c, G, X0, 10.0, sensors=True, rate_cutoff_hz=40, comp=comp)
    late = r["t"] >= 3.0
    mx = np.degrees(np.nanmax(np.abs(r["X"][late, :2]), axis=0))
    return bool(r["fell"] is None and mx[0] < 0.1 and mx[1] < 1.0)


@pytest.mark.parametrize("body, comp, at_rest", [
    (dict(tau_c=0.0), None, True),                                  # no friction: nothing to cycle
    (dict(), Compensation(dither=0.2), True),                       # the dither removes the cycle
    (dict(tau_c=2.0), Compensation(dither=0.1), True),
    (dict(tau_c=2.0), Compensation(dither=0.05), False),            # too small for twice the friction
    (dict(), Compensation(dither=0.02), False),
])
def test_none_exactly_where_the_plant_comes_to_rest(body, comp, at_rest):
    c = cart(**body)
    pr = predict(c, NEW, comp)
    assert rests(c, NEW, comp) is at_rest
    assert (pr["verdict"] == "none") is at_rest


def test_analyze_reports_the_cycle(capsys):
    g = ["--K-alpha", "-0.31145", "--C-alpha", "0.048773", "--K-phi", "2.90987"]
    assert main(["model", "analyze"] + g) in (0, None)
    out = capsys.readouterr().out
    line = [s for s in out.splitlines() if s.startswith("friction limit cycle")]
    assert len(line) == 1 and "period" in line[0] and "alpha +-" in line[0]
    assert main(["model", "analyze", "--json", "--dither", "0.2"] + g) in (0, None)
    fc = json.loads(capsys.readouterr().out)["friction_cycle"]
    assert fc["verdict"] == "none" and fc["limit_cycle"] is None and fc["compensation"]["dither"] == 0.2
    assert main(["model", "analyze", "--dither", "0.2"] + g) in (0, None)
    assert "friction limit cycle (describing function): none" in capsys.readouterr().out


def test_analyze_refuses_bad_compensation(capsys):
    g = ["--K-alpha", "-0.31145", "--C-alpha", "0.048773", "--K-phi", "2.90987"]
    with pytest.raises(SystemExit) as exc:
        main(["model", "analyze", "--dither-ticks", "0"] + g)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "dither-ticks" in err[-1] and "Traceback" not in "".join(err)
