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
    assert methods == ["none", "feedforward", "dither", "dither (2x by DF)", "observer", "observer (fast)",
                       "integrator"]
    for r in quick["rows"]:
        assert list(r["results"]) == ["0.5x", "2x", "sharp 2x", "2x, 4000 rpm"]
        for m in r["results"].values():
            assert set(m) == {"phi", "alpha", "rms_duty", "fell", "rest"}
    assert set(quick["tuning"]) == {"feedforward", "dither", "observer", "integrator"}
    json.dumps(quick, allow_nan=False)


def test_kept_method_rests_where_the_others_do_not(quick):
    """The measured conclusion of docs/friction.md: the disturbance observer with the fast Q is
    at rest from 0.5x to 2x friction, with the sharp law, and with the wheel slower than its
    model says; no compensation, the feedforward, the integrator and the dither tuned on the
    nominal cart miss at 2x, and the dither the describing function sizes for 2x misses when
    the wheel is slower than the model it was sized on."""
    rows = {r["method"]: r for r in quick["rows"]}
    assert quick["kept"]["method"] == "observer (fast)"
    assert all(m["rest"] for m in rows["observer (fast)"]["results"].values())
    for other in ("none", "feedforward", "integrator", "dither"):
        assert not rows[other]["results"]["2x"]["rest"], other
    assert rows["dither"]["results"]["0.5x"]["rest"]
    df = rows["dither (2x by DF)"]["results"]
    assert df["2x"]["rest"] and df["sharp 2x"]["rest"] and not df["2x, 4000 rpm"]["rest"]
    # and it costs less than the dither that rests at 2x
    cost = {k: max(m["rms_duty"] for m in rows[k]["results"].values()) for k in ("observer (fast)", "dither (2x by DF)")}
    assert cost["observer (fast)"] < 0.5 * cost["dither (2x by DF)"]


def test_command(capsys, monkeypatch):
    monkeypatch.setattr(S, "QUICK_PLANTS", S.QUICK_PLANTS[:1])     # the wiring, not the figures again
    assert main(["model", "friction-study", "--quick", "--json"]) in (0, None)
    captured = capsys.readouterr()
    res = json.loads(captured.out)
    assert res["plants"] == ["0.5x"] and len(res["rows"]) == 7
    assert "friction-study: run" in captured.err
