"""Gain schedule on flywheel speed: stable range, dense check, design, CLI."""

import json
import math

import numpy as np
import pytest

from gyrocart import exits
from gyrocart.cli import main
from gyrocart.model import schedule as S
from gyrocart.model.cart import load_cart
from gyrocart.model.design import lqr
from gyrocart.model.gains import Gains
from gyrocart.model.linear import damping, is_stable, poles


@pytest.fixture(scope="module")
def cart():
    return load_cart()


@pytest.fixture(scope="module")
def fixed(cart):
    """The 5000 rpm LQR design with alpha weighted at 30 deg: the firmware's default gains
    before the friction compensation (design's default weights are 10 deg now)."""
    return Gains(**lqr(cart, dict(alpha=math.radians(30)))["gains"])


@pytest.fixture(scope="module")
def sched(cart):
    return S.design_schedule(cart, 2000, 5000, zeta=0.25, decay=0.5)


def _stable(cart, G, rpm):
    return bool(is_stable(S.at_speed(cart, rpm), G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot))


def test_fixed_5000_set_is_unstable_at_low_speed(cart, fixed):
    an = poles(cart, fixed)
    assert min(damping(an)) > 0.5                      # well damped at 5000 rpm
    rng = S.stable_speed_range(cart, fixed, 0, 10000)
    assert len(rng) == 1
    lo, hi = rng[0]
    assert 2300 < lo < 2800 and hi == 10000
    # the edge is where the exact test changes its verdict
    assert not _stable(cart, fixed, lo - 0.5) and _stable(cart, fixed, lo + 0.5)
    assert not _stable(cart, fixed, 2000) and _stable(cart, fixed, 5000)
    p = poles(S.at_speed(cart, 2000), fixed)
    assert max(p.real) > 1.0                           # diverges in about a second


def test_schedule_passes_dense_check_and_off_grid(cart, sched):
    assert sched["ok"] and sched["check"]["ok"]
    pts = sched["points"]
    assert pts[0][0] == 2000 and pts[-1][0] == 5000 and len(pts) <= S.MAX_POINTS_FIRMWARE
    assert sched["check"]["speeds_checked"] >= 600
    # independently, at speeds off the 5 rpm grid
    rng = np.random.default_rng(3)
    for r in rng.uniform(2000, 5000, 40):
        G = S.interpolate(pts, r)
        p = poles(S.at_speed(cart, r), G)
        assert min(damping(p)) >= 0.25 and max(p.real) <= -0.5, r


def test_too_coarse_schedule_fails_and_refinement_adds_points(cart, fixed):
    one = S.check_schedule(cart, [(5000, fixed)], 2000, 5000)
    assert not one["ok"] and not one["stable_everywhere"]
    assert one["failing"][0][0] == 2000 and 3000 < one["failing"][0][1] < 4000
    r = S.design_schedule(cart, 2000, 5000, n_start=1, refine=False)
    assert not r["ok"]
    r = S.design_schedule(cart, 2000, 5000, n_start=1, refine=True)
    assert r["ok"] and len(r["points"]) == 2 and r["history"][0]["ok"] is False
    # a schedule whose lowest point is above the range it must cover fails below it
    hi_only = [(p, S.design_point(cart, p, start=(5000, fixed))) for p in (3000, 5000)]
    chk = S.check_schedule(cart, hi_only, 2000, 5000)
    assert not chk["ok"] and chk["failing"][0][0] == 2000


def test_interpolate_points_between_and_clamped():
    a, b = Gains(-1.0, 1.0, 2.0, 0.0), Gains(-3.0, 2.0, 4.0, 1.0)
    pts = [(1000, a), (3000, b)]
    assert S.interpolate(pts, 1000) == a and S.interpolate(pts, 3000) == b
    assert S.interpolate(pts, 0) == a and S.interpolate(pts, 9000) == b
    m = S.interpolate(pts, 1500)
    assert m.K_alpha == pytest.approx(-1.5) and m.C_alpha == pytest.approx(1.25) and m.K_phidot == pytest.approx(0.25)
    with pytest.raises(Exception):
        S.interpolate([(3000, a), (1000, b)], 2000)


def test_hold_floor_below_lowest_point(cart, sched):
    floor = S.hold_floor(cart, sched["points"])
    assert floor is not None and floor < 2000
    G0 = sched["points"][0][1]
    assert _stable(cart, G0, floor + 1) and not _stable(cart, G0, floor - 1)


def test_cli_schedule_json_and_png(tmp_path, capsys):
    png = tmp_path / "s.png"
    assert main(["model", "schedule", "--json", "--png", str(png), "--step-rpm", "20"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["ok"] and r["check"]["ok"] and r["fixed"]["ok"] is False
    assert r["points"][0]["rpm"] == 2000 and r["points"][-1]["rpm"] == 5000
    assert r["fixed"]["stable_rpm"][0][0] > 2300
    assert png.read_bytes()[:4] == b"\x89PNG"
    # not enough points allowed: exit status 1 and the failing range reported
    assert main(["model", "schedule", "--json", "--points", "1", "--max-points", "1", "--step-rpm", "50"]) == exits.CHECK_FAILED
    r = json.loads(capsys.readouterr().out)
    assert not r["ok"] and r["check"]["failing"]


def test_cli_speeds(capsys):
    assert main(["model", "speeds", "--json", "--K-alpha", "-0.1434", "--C-alpha", "0.05578",
                 "--K-phi", "3.1765"]) in (0, None)
    r = json.loads(capsys.readouterr().out)
    assert 2500 < r["stable_rpm"][0][0] < 2600
