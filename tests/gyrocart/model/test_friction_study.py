"""The comparison of the gimbal friction compensations (gyrocart.model.friction_study)."""

import json

import numpy as np
import pytest

from gyrocart.cli import main
from gyrocart.model import closedloop
from gyrocart.model import friction_study as S
from gyrocart.model.cart import load_cart
from gyrocart.model.compensation import Compensation


def test_runner_is_closedloop_run():
    """The study's runner with a Compensation is closedloop.run(sensors=True, rate_cutoff_hz=40)."""
    c = load_cart(None)
    comp = Compensation(coulomb=0.02, width=0.05, viscous=1e-3, dither=0.1, dither_ticks=7)
    a = closedloop.run(c, S.GAINS, S.X0, 2.0, sensors=True, rate_cutoff_hz=40, comp=comp)
    b = S.run(c, S.GAINS, S.Fixed(comp), duration=2.0)
    assert np.array_equal(a["X"], b["X"], equal_nan=True)
    assert np.array_equal(a["duty_gimbal"], b["duty_gimbal"], equal_nan=True)


def test_observer_estimates_a_constant_torque():
    """With the plant held still and a constant commanded torque the observer reads it back:
    its model's torque balance, not a fit to this case."""
    c = load_cart(None)
    ob = S.Observer(c, 10.0)
    for k in range(2000):
        est = ob.torque(k, dict(phi=0.0, alpha=0.0, phidot=0.0, alphadot=0.0, M_applied=0.03))
    assert est == pytest.approx(0.03, rel=1e-6)


@pytest.fixture(scope="module")
def quick():
    return S.study(load_cart(None), plants=S.QUICK_PLANTS)


def test_study_structure(quick):
    methods = [r["method"] for r in quick["rows"]]
    assert methods == ["none", "feedforward", "dither", "dither (2x by DF)", "observer", "integrator"]
    for r in quick["rows"]:
        assert list(r["results"]) == ["0.5x", "2x", "sharp 2x"]
        for m in r["results"].values():
            assert set(m) == {"phi", "alpha", "rms_duty", "fell", "rest"}
    assert set(quick["tuning"]) == {"feedforward", "dither", "observer", "integrator"}
    json.dumps(quick, allow_nan=False)


def test_kept_method_rests_where_the_others_do_not(quick):
    """The measured conclusion of docs/friction.md: the dither, its amplitude the describing
    function's for twice the friction, is at rest from 0.5x to 2x and with the sharp law;
    the feedforward and the integrator tuned on the nominal cart, and no compensation, are not."""
    rows = {r["method"]: r for r in quick["rows"]}
    assert quick["kept"]["method"] == "dither (2x by DF)"
    assert all(m["rest"] for m in rows["dither (2x by DF)"]["results"].values())
    for other in ("none", "feedforward", "integrator"):
        assert not rows[other]["results"]["2x"]["rest"], other
    # the cheapest dither that rests on the nominal plant is too small for twice the friction
    assert rows["dither"]["results"]["0.5x"]["rest"] and not rows["dither"]["results"]["2x"]["rest"]


def test_command(capsys):
    assert main(["model", "friction-study", "--quick", "--json"]) in (0, None)
    captured = capsys.readouterr()
    res = json.loads(captured.out)
    assert res["plants"] == ["0.5x", "2x", "sharp 2x"] and res["kept"] is not None
    assert "friction-study: run" in captured.err
