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
    """The rule on the shipped cart: the observer (160 Hz) and the 0.0958 N m dither both rest on
    every friction; the dither's worst residual alpha is smaller (0.36 against 0.49 deg) but the
    observer costs a third of its RMS duty: the observer, the firmware's default, is designed,
    and the report has both candidates with their verdicts and checks."""
    G = Gains(**lqr(cart)["gains"])
    comp, cands, note = D.design_compensation(cart, G)
    assert [c["name"] for c in cands] == ["observer 160 Hz", "dither 0.0958 N m"]
    obs, dith = cands
    assert obs["robust"] and dith["robust"] and len(obs["frictions"]) == 4 and len(obs["checks"]) == 4
    assert obs["rms_duty"] < dith["rms_duty"] / 2 and dith["alpha_max_deg"] < obs["alpha_max_deg"]
    assert comp == Compensation(observer_hz=D.OBSERVER_HZ, observer_max=D.OBSERVER_MAX)
    assert note.startswith("at rest on every friction tried, the least worst-case RMS gimbal duty")


def _rank(r):
    return 0 if r["fell_at"] is not None else 2 if r["at_rest"] else 1


@pytest.fixture(scope="module")
def seed7_rows():
    return C.compare([C.shipped()] + C.draw(3, seed=7))


@pytest.mark.parametrize("i", [0, 1, 2, 3])
def test_random_carts_designed_set_does_at_least_as_well_as_the_defaults(seed7_rows, i):
    """Carts drawn (seeded) in the ranges of designcompare.RANGES, friction unknown to the design: on
    each the designed set is at least as good as the old defaults (uncompensated), the new ones
    (alpha-10 gains + the disturbance observer, its model the shipped cart's) and the dither
    defaults (the same gains + 0.2 N m dither): designcheck.at_least_as_well, the rule design
    itself uses - at rest where they are, not falling where they do not, and its residual alpha
    at most 0.1 deg larger."""
    r = seed7_rows[i]
    assert D.DEFAULTS_MARGIN_DEG == 0.1
    for name in ("old_defaults", "new_defaults", "dither_defaults"):
        ok, why = D.at_least_as_well({"built": r["designed"]}, {"built": r[name]})
        assert ok, (r["label"], name, why, r["designed"]["verdict"], r[name]["verdict"])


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


def test_design_rule_takes_the_least_duty_among_those_at_rest_everywhere():
    def cand(name, robust, alpha, duty):
        return dict(name=name, robust=robust, alpha_max_deg=alpha, rms_duty=duty, worst="2x friction")
    obs, both, dith = cand("observer", True, 0.49, 0.03), cand("both", True, 0.47, 0.05), cand("dither", True, 0.36, 0.10)
    i, note = D.choose([obs, both, dith])
    assert i == 0 and "least worst-case RMS gimbal duty (0.030" in note
    assert D.choose([dith, both])[0] == 1
    # only those at rest everywhere count, however cheap or quiet the others
    assert D.choose([cand("observer", False, 0.30, 0.01), dith])[0] == 1
    # none at rest everywhere: the smallest worst-case residual, said so
    i, note = D.choose([cand("observer", False, 1.4, 0.03), cand("dither", False, None, None)])
    assert i == 0 and note.startswith("NONE of the 2 candidates")


def _verdict(alpha):
    return dict(at_rest=alpha < 1.0, fell_at=None, phi_max_deg=0.01, alpha_max_deg=alpha, rms_duty=0.03,
                verdict="AT REST" if alpha < 1.0 else "CYCLES")


def test_at_least_as_well():
    rest, quiet, cycle = _verdict(0.4), _verdict(0.3), _verdict(2.0)
    fell = dict(cycle, at_rest=False, fell_at=1.2, phi_max_deg=None, alpha_max_deg=None, rms_duty=None, verdict="FALLS")
    assert D.at_least_as_well({"a": _verdict(0.5), "b": quiet}, {"a": rest, "b": quiet})[0]
    ok, why = D.at_least_as_well({"a": _verdict(0.51), "b": quiet}, {"a": rest, "b": quiet})
    assert not ok and "0.51 deg on a, more than the defaults' 0.40 + 0.1 deg" in why
    ok, why = D.at_least_as_well({"a": cycle, "b": quiet}, {"a": rest, "b": _verdict(2.5)})
    assert not ok and why.startswith("not at rest on a, where the defaults are")
    assert not D.at_least_as_well({"a": fell}, {"a": cycle})[0]
    assert D.at_least_as_well({"a": cycle, "b": rest}, {"a": fell, "b": rest})[0]


@pytest.fixture
def fake_check(monkeypatch):
    """designcheck.check replaced by a fast stand-in: the defaults (whose observer carries the
    shipped cart's model) rest at 0.8 deg alpha; a designed set at 0.1 K_phi/|K_alpha| deg, the
    tilt count's floor (LQR, shipped cart: 0.93 at the 10 deg weight, 0.76 at 7, 0.66 at 5)."""
    class Fake:
        defaults_alpha = 0.8

    def check(cart, gains, comp=None, psidot=0.0, rate_cutoff_hz=D.RATE_CUTOFF_HZ, observer_cart=None):
        alpha = Fake.defaults_alpha if observer_cart is not None else 0.1 * gains.K_phi / abs(gains.K_alpha)
        return dict(_verdict(alpha), settle_s=1.0, from_s=D.REST_FROM_S, duration_s=D.DURATION_S,
                    phi0_deg=D.PHI0_DEG, alpha0_deg=D.ALPHA0_DEG, rate_cutoff_hz=rate_cutoff_hz)
    monkeypatch.setattr(D, "check", check)
    return Fake


def test_the_ladder_stops_at_the_first_rung_at_least_as_good(cart, fake_check):
    designs = {a: Gains(**lqr(cart, dict(alpha=math.radians(a)))["gains"]) for a in D.ALPHA_RUNGS_DEG}
    asked = []

    def gains_for(a):
        asked.append(a)
        return designs[a]
    rung, res = D.design_on_rungs(cart, gains_for, D.ALPHA_RUNGS_DEG)
    assert rung == 7.0 and asked == [10.0, 7.0]
    cmp_ = res["comparison"]
    assert cmp_["laddered"] and cmp_["taken"] == 1 and [t["alpha_deg"] for t in cmp_["rungs"]] == [10.0, 7.0]
    assert [t["at_least_as_well"] for t in cmp_["rungs"]] == [False, True]
    assert "more than the defaults' 0.80 + 0.1 deg" in cmp_["rungs"][0]["why"]
    assert cmp_["stopped"].startswith("alpha weight 7 deg does at least as well")
    assert res["compensation"]["observer_hz"] == D.OBSERVER_HZ       # the cheapest at rest everywhere
    # no rung as good (defaults at 0.5 deg): all three tried, the closest taken, said so
    fake_check.defaults_alpha = 0.5
    del asked[:]
    rung, res = D.design_on_rungs(cart, gains_for, D.ALPHA_RUNGS_DEG)
    assert rung == 5.0 and asked == [10.0, 7.0, 5.0]
    assert res["comparison"]["stopped"].startswith("NONE of the 3 rungs tried does at least as well")


def test_cli_design_ladders_only_without_max_alpha(fake_check, capsys):
    assert main(["model", "design", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    c = r["comparison"]
    assert c["laddered"] and [t["alpha_deg"] for t in c["rungs"]] == [10.0, 7.0] and c["taken"] == 1
    assert r["gains"]["K_alpha"] == pytest.approx(c["rungs"][1]["gains"]["K_alpha"])
    # given, the weight is used as it is: one rung, the comparison reported all the same
    assert main(["model", "design", "--json", "--max-alpha", "10"]) == 0
    r = json.loads(capsys.readouterr().out)
    c = r["comparison"]
    assert not c["laddered"] and len(c["rungs"]) == 1 and not c["rungs"][0]["at_least_as_well"]
    assert c["stopped"].startswith("alpha weight 10 deg does NOT do as well as the firmware's defaults")
    assert main(["model", "design", "--max-alpha", "10"]) == 0
    out = capsys.readouterr().out
    assert "against the firmware's defaults" in out and "does NOT do as well" in out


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


def test_firmware_gains_are_the_firmwares_defaults(cart):
    """designcheck.FIRMWARE_GAINS (the defaults design compares with) are k_alpha, c_alpha, k_phi
    of the firmware's table through the gains' scales for the shipped cart, to their rounding."""
    from gyrocart.device.units import GainScales
    from gyrocart.hil.fwparams import default_elf, load_table
    from gyrocart.model import motor
    from repo_paths import ROOT
    table = load_table(default_elf(ROOT))
    fw = [table[n].scaled(table[n].default) for n in ("k_alpha", "c_alpha", "k_phi", "k_phidot")]
    si = GainScales.for_cart(cart, motor).to_si(*fw)
    G = D.FIRMWARE_GAINS
    assert si == pytest.approx((G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot), rel=1e-3, abs=1e-9)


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
    assert r["check"]["at_rest"] and r["compensation"]["observer_hz"] == 160 and r["compensation_designed"]
    assert r["compensation"]["dither"] == 0
    assert [c["name"] for c in r["compensation_candidates"]] == ["observer 160 Hz", "dither 0.0958 N m"]
    assert r["compensation_note"].startswith("at rest on every friction tried")
    # the shipped cart: the first rung (alpha 10 deg, the firmware's default gains) does as well
    # as the firmware's defaults
    c = r["comparison"]
    assert c["laddered"] and c["taken"] == 0 and len(c["rungs"]) == 1 and c["rungs"][0]["at_least_as_well"]
    assert r["gains"]["K_alpha"] == pytest.approx(D.FIRMWARE_GAINS.K_alpha, rel=1e-4)
    assert c["defaults"]["robust"] and c["defaults"]["compensation"]["observer_hz"] == 160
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


def test_a_rung_without_a_design_is_left_out_of_the_ladder():
    """An LQR weight with no stabilizing design (seen on a cart with a slow flywheel at 5 deg)
    drops out of the ladder instead of ending the design; alone, or with no rung designable,
    its error is the user's (status 2)."""
    from gyrocart.model.design import NoDesign

    def one(a):
        if a == 5.0:
            raise NoDesign("no stabilizing three-gain LQR design found for these weights")
        return a * 2

    assert D.designable((10.0, 7.0, 5.0), one) == {10.0: 20.0, 7.0: 14.0}
    with pytest.raises(NoDesign):
        D.designable([5.0], one)
    with pytest.raises(NoDesign):
        D.designable((5.0, 5.0), one)
