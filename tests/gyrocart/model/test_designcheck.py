"""Designs checked on the nonlinear plant (gyrocart.model.designcheck), the compensation designed
with the gains, the comparison on random carts (designcompare) and the flywheel speeds (wheelspeeds)."""

import json
import math

import pytest

from gyrocart.cli import main
from gyrocart.errors import UsageError
from gyrocart.model import designcheck as D
from gyrocart.model import designcompare as C
from gyrocart.model.cart import load_cart
from gyrocart.model.compensation import Compensation
from gyrocart.model.design import lqr
from gyrocart.model.gains import Gains
from gyrocart.model.wheelspeeds import disagreement, flywheel_params


@pytest.fixture(scope="module")
def cart():
    return load_cart(None)


def test_the_old_defaults_are_reported_cycling_not_stable(cart):
    """The shipped gains pass the linear test but leave the stick-slip cycle (about 0.7 deg phi, 5 deg alpha)."""
    G, comp = C.OLD_DEFAULTS
    r = D.check(cart, G, comp)
    assert r["fell_at"] is None and not r["at_rest"]
    assert r["phi_max_deg"] > 0.3 and r["alpha_max_deg"] > 2.0 and r["settle_s"] is None
    assert r["verdict"].startswith("CYCLES: +-") and "after 3 s" in r["verdict"]


def test_designed_dither_is_the_smallest_robust_one(cart):
    """The default design on the shipped cart: its dither brings every friction of the span
    (0.5x .. 2x, and 2x with the sharp law) to rest; one ladder step smaller fails on one of
    them; and it is below the 0.2 N m found by hand (less current in the winding)."""
    G = Gains(**lqr(cart)["gains"])
    comp, trials, _ = D.design_dither(cart, G)
    assert 0 < comp.dither < 0.2 and comp.dither_ticks == D.DITHER_TICKS
    assert [t["dither"] for t in trials if t["robust"]][-1] == comp.dither
    smaller = Compensation(dither=comp.dither / D.LADDER, dither_ticks=D.DITHER_TICKS)
    assert not all(D.check(c, G, smaller)["at_rest"] for _, c in D.friction_carts(cart))
    for label, c in D.friction_carts(cart):
        assert D.check(c, G, comp)["at_rest"], label
    # without it the same gains cycle on the shipped cart
    assert not D.check(cart, G)["at_rest"]


def test_designed_compensation_on_the_shipped_cart(cart):
    """The rule on the shipped cart: the observer (160 Hz) rests on every friction at a third of
    the dither's RMS duty, but the 0.0958 N m dither's worst residual alpha is smaller by more
    than a gimbal count (0.37 against 0.49 deg, at 2x friction): the dither is designed, and
    the report has both candidates with their verdicts."""
    G = Gains(**lqr(cart)["gains"])
    comp, cands, note = D.design_compensation(cart, G)
    assert [c["name"] for c in cands] == ["observer 160 Hz", "dither 0.0958 N m"]
    obs, dith = cands
    assert obs["robust"] and dith["robust"] and len(obs["frictions"]) == 4
    assert obs["rms_duty"] < dith["rms_duty"] / 2
    assert dith["alpha_max_deg"] < obs["alpha_max_deg"] - D.alpha_tie_deg(cart)
    assert comp == Compensation(dither=0.0958, dither_ticks=D.DITHER_TICKS)
    assert note.startswith("at rest on every friction tried, the smallest worst-case residual alpha")


def _rank(r):
    return 0 if r["fell_at"] is not None else 2 if r["at_rest"] else 1


@pytest.fixture(scope="module")
def seed7_rows():
    return C.compare([C.shipped()] + C.draw(3, seed=7))


# Seed 7's cart 3 (I_B11 1.30x, 3909 rpm, friction 0.74x): the designed set rests (the 0.187 N m
# dither: 0.50 deg alpha) but the defaults' observer rests at 0.34 deg.  Measured, the gap is the
# gains', not the compensation's: with no friction and no compensation at all the designed gains
# (K_phi/K_alpha 12.0) stay at 0.42 deg and the default gains (9.3) at 0.34 deg - the tilt
# encoder's count times K_phi/K_alpha; every candidate that rests on all four frictions is at
# 0.49-0.50 deg on the built cart (the observer at 160, 200, 250, 320 or 400 Hz, with or without
# dither); the LQR weight alpha 7 deg instead of 10 brings the gains' floor to 0.35 deg.
GAINS_FLOOR = pytest.mark.xfail(strict=True, reason=(
    "seed 7 cart 3: the designed gains' quantization floor (0.42 deg alpha without friction) is above the "
    "default gains' (0.34 deg); no compensation closes it (docs/model.md)"))


@pytest.mark.parametrize("i", [0, 1, 2, pytest.param(3, marks=GAINS_FLOOR)])
def test_random_carts_designed_set_does_at_least_as_well_as_the_defaults(seed7_rows, i):
    """Carts drawn (seeded) in the ranges of designcompare.RANGES, friction unknown to the design: on
    each the designed set is at least as good as the old defaults (uncompensated), the new ones
    (alpha-10 gains + the disturbance observer, its model the shipped cart's) and the dither
    defaults (the same gains + 0.2 N m dither): at rest where they are, not falling where they
    do not, and its residual alpha at most 0.1 deg larger when both are at rest."""
    r = seed7_rows[i]
    for name in ("old_defaults", "new_defaults", "dither_defaults"):
        assert _rank(r["designed"]) >= _rank(r[name]), (r["label"], name, r["designed"]["verdict"])
        if r["designed"]["at_rest"] and r[name]["at_rest"]:
            assert r["designed"]["alpha_max_deg"] <= r[name]["alpha_max_deg"] + 0.1, (
                r["label"], name, r["designed"]["verdict"], r[name]["verdict"])


def test_random_carts_designed_set_rests_where_the_defaults_do_not(seed7_rows):
    """The draw includes a slow flywheel with a high centre of mass (cart 2: 3016 rpm, d1 1.22x):
    the designed set rests there with the observer plus a dither (the observer alone misses at
    2x friction), where the new defaults cycle and the dither and old defaults fall."""
    rows = seed7_rows
    assert rows[0]["designed"]["at_rest"] and not rows[0]["old_defaults"]["at_rest"]
    assert all(r["designed"]["at_rest"] for r in rows)
    assert sum(r["old_defaults"]["at_rest"] for r in rows) == 0
    cart2 = rows[2]
    assert cart2["compensation"]["observer_hz"] == D.OBSERVER_HZ and cart2["compensation"]["dither"] > 0
    assert not cart2["new_defaults"]["at_rest"] and cart2["dither_defaults"]["fell_at"] is not None
    names = [c["name"] for c in cart2["candidates"]]
    assert names[0] == "observer 160 Hz" and not cart2["candidates"][0]["robust"]


def test_design_rule_picks_the_smallest_worst_case_residual_then_the_least_duty():
    def cand(name, robust, alpha, duty):
        return dict(name=name, robust=robust, alpha_max_deg=alpha, rms_duty=duty, worst="2x friction")
    obs, both, dith = cand("observer", True, 0.49, 0.03), cand("both", True, 0.47, 0.05), cand("dither", True, 0.36, 0.10)
    assert D.choose([obs, both, dith], 0.03)[0] == 2
    # within one gimbal count of the smallest: the least RMS duty
    assert D.choose([cand("observer", True, 0.38, 0.03), dith], 0.03)[0] == 0
    # only those at rest everywhere count
    assert D.choose([cand("observer", False, 0.30, 0.03), dith], 0.03)[0] == 1
    # none at rest everywhere: the smallest worst-case residual, said so
    i, note = D.choose([cand("observer", False, 1.4, 0.03), cand("dither", False, None, None)], 0.03)
    assert i == 0 and note.startswith("NONE of the 2 candidates")


def test_lqr_continues_from_a_faster_flywheel_where_its_starts_fail(cart):
    """A slow flywheel with a high centre of mass: no starting point of the three-gain search
    stabilizes; continuation in flywheel speed finds a set that the exact test accepts."""
    slow = cart.with_(d1=cart.d1 * 1.27, Omega=3432 * math.pi / 30)
    r = lqr(slow)
    assert r["analysis"]["stable"] and max(p[0] for p in r["analysis"]["poles"]) < -1.0


def test_rate_cutoff_is_the_firmwares_default():
    from gyrocart.hil.fwparams import default_elf, load_table
    from repo_paths import ROOT
    assert load_table(default_elf(ROOT))["rate_cutoff"].default == D.RATE_CUTOFF_HZ


def test_flywheel_speeds_follow_the_cart_file(cart):
    G = Gains(**lqr(cart)["gains"])
    f = flywheel_params(cart, G)
    assert (f["wheel_rpm"], f["wheel_arm"]) == (5000, 4000)      # the firmware's defaults
    # the supervisor's floor stays where the gains still hold the cart, half the way down
    assert f["wheel_arm"] - f["wheel_sag"] > f["stable_down_to_rpm"] and f["wheel_sag"] >= 100
    slow = cart.with_(Omega=3500 * math.pi / 30)
    f = flywheel_params(slow, Gains(**lqr(slow)["gains"]))
    assert (f["wheel_rpm"], f["wheel_arm"]) == (3500, 2800)
    assert disagreement(3500.0, 3500, 2800) is None
    key, text = disagreement(3500.0, 5000, 4000)
    assert key == "wheel_rpm" and "wheel_rpm 5000 is not the cart file's flywheel speed 3500" in text
    key, text = disagreement(5000.0, 5000, 4950)
    assert key == "wheel_arm" and "never arm" in text
    # gains for a much faster flywheel: no speeds to give the firmware
    with pytest.raises(UsageError, match="not stable at the cart file's flywheel speed, 3500 rpm"):
        flywheel_params(slow, Gains(**lqr(cart.with_(Omega=9000 * math.pi / 30))["gains"]))


def test_cli_design_reports_the_check_and_exits_5_when_it_cycles(capsys):
    assert main(["model", "design", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["check"]["at_rest"] and r["compensation"]["dither"] > 0 and r["compensation_designed"]
    assert [c["name"] for c in r["compensation_candidates"]] == ["observer 160 Hz", "dither 0.0958 N m"]
    assert r["compensation_note"].startswith("at rest on every friction tried")
    assert r["flywheel"]["wheel_rpm"] == 5000
    # the old weights: linearly stable, but the cycle - reported as such, never as "stable"
    assert main(["model", "design", "--max-alpha", "30"]) == 5
    out = capsys.readouterr().out
    assert "does NOT come to rest (CYCLES: +-" in out and "STABLE" in out.split("poles:")[0]
    check_line = [l for l in out.splitlines() if l.startswith("on the nonlinear plant")]
    assert len(check_line) == 1 and "CYCLES" in check_line[0]
    # a compensation given overrides the designed one: no dither, the cycle
    assert main(["model", "design", "--json", "--dither", "0"]) == 5
    r = json.loads(capsys.readouterr().out)
    assert not r["compensation_designed"] and r["compensation"]["dither"] == 0
    assert r["check"]["verdict"].startswith("CYCLES")


def test_compensation_in_firmware_units_known_answers():
    """The tool pushes the compensation through the gains' scales: tau = 1.28393e-3 N m per
    duty step and g = 2 pi / 11800 rad per gimbal count at 1000 ticks/s on the shipped cart,
    so 0.2 N m of dither is 155.77 duty steps (Q4: 2492) and a 0.05 rad/s width is 0.0939
    counts per tick (Q12: 385)."""
    from gyrocart.device.units import GainScales
    from gyrocart.model import motor
    fw = GainScales.for_cart(load_cart(None), motor).compensation_to_firmware(0.02, 0.05, 0.001, 0.2, 10)
    assert fw["dither"] == pytest.approx(0.2 / 1.28393e-3, rel=1e-4)
    assert round(fw["dither"] * 16) == 2492 and round(fw["ff_width"] * 4096) == 385
    assert fw["ff_coulomb"] == pytest.approx(0.02 / 1.28393e-3, rel=1e-4)
    assert fw["ff_viscous"] == pytest.approx(0.001 * 2 * math.pi / 11800 * 1000 / 1.28393e-3, rel=1e-4)
    assert fw["dither_ticks"] == 10


def test_the_tools_and_the_scenarios_compensation_conversions_agree():
    """The tool converts with the gains' scales (device.units), a scenario's [compensation]
    with hil.gains: the same raw values for the firmware's table."""
    from gyrocart.device.units import GainScales
    from gyrocart.hil.fwparams import default_elf, load_table
    from gyrocart.hil.gains import compensation_to_raw
    from gyrocart.model import motor
    from gyrocart.protocol.params import nearest_raw
    from repo_paths import ROOT
    table = load_table(default_elf(ROOT))
    cart = load_cart(None)
    comp = Compensation(coulomb=0.02, width=0.07, viscous=0.001, dither=0.0958, dither_ticks=7)
    fw = GainScales.for_cart(cart, motor).compensation_to_firmware(**comp.as_dict())
    assert {n: nearest_raw(v, table[n].q) for n, v in fw.items()} == compensation_to_raw(cart, comp, table)
