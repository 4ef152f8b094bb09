"""The host-side logic that needs no device: units and ranges of parameters,
lost-frame accounting, the SI <-> firmware gain conversion."""

import math
import os

import pytest

from gyrocart.device.errors import ParameterError
from gyrocart.device.params import ParamInfo, ParamTable, format_value, parse_assignments
from gyrocart.device.records import SeqTracker
from gyrocart.device.units import GainScales
from repo_paths import ROOT

K = ParamInfo(id=0, name="k_alpha", type=3, q=12, min=-32768, max=32767, default=-322,
              unit="duty/count")
N = ParamInfo(id=1, name="duty_max", type=2, q=0, min=0, max=799, default=600, unit="duty")


def test_scaled_values_and_exact_text():
    assert K.scaled(-322) == -322 / 4096
    assert N.scaled(600) == 600 and isinstance(N.scaled(600), int)
    # the printed value reads back to the same raw value, for every raw value
    for raw in range(-32768, 32768, 97):
        assert K.to_raw(format_value(K, raw)) == raw
    assert K.to_raw("-0.0786") == round(-0.0786 * 4096)      # nearest step
    assert K.to_raw("1/8") == 512 and K.to_raw(" 2e-1 ") == round(0.2 * 4096)


def test_ranges_are_checked_in_scaled_units():
    assert K.to_raw(32767 / 4096) == 32767
    with pytest.raises(ParameterError, match=r"out of range \[-8.0, 7.999"):
        K.to_raw("8")
    with pytest.raises(ParameterError, match="out of range"):
        N.to_raw(800)
    with pytest.raises(ParameterError, match="not a number"):
        N.to_raw("fast")


def test_assignments_all_checked_before_any_is_used():
    table = ParamTable([K, N])
    assert table.raw_assignments({"k_alpha": "0.5", "duty_max": 10}) == [(K, 2048), (N, 10)]
    with pytest.raises(ParameterError) as e:
        table.raw_assignments({"k_alpha": "99", "nope": 1, "duty_max": 1})
    assert "k_alpha" in str(e.value) and "nope" in str(e.value)
    assert parse_assignments(["a=1", "b = -2.5"]) == {"a": "1", "b": "-2.5"}
    for bad in (["a"], ["=1"], ["a="], ["a=1", "a=2"]):
        with pytest.raises(ParameterError):
            parse_assignments(bad)


def test_seq_tracker_counts_gaps_across_the_wrap():
    t = SeqTracker()
    for seq in (65533, 65534, 0, 1, 4, 5):       # 65535 lost, then 2 and 3
        t.update(seq)
    assert (t.received, t.lost) == (6, 3)
    t.update(5)                                  # a duplicate is not a loss
    t.update(3)                                  # nor is going back (a restart)
    assert t.lost == 3


def test_gain_conversion_round_trip_and_known_value():
    s = GainScales(rad_per_gimbal_count=2 * math.pi / 8000, rad_per_tilt_count=math.radians(0.05),
                   torque_per_duty=3e-3, control_hz=1000, motor_damping=0.01)
    si = (-0.3, 0.05, 1.2, 0.02)
    fw = s.to_firmware(*si)
    # K_alpha [N m/rad] * rad/count / (N m/duty) = duty/count
    assert fw["k_alpha"] == pytest.approx(-0.3 * (2 * math.pi / 8000) / 3e-3)
    # the firmware adds only what the motor's own damping does not give
    assert fw["c_alpha"] == pytest.approx((0.05 - 0.01) * (2 * math.pi / 8000) * 1000 / 3e-3)
    assert s.to_si(**fw) == pytest.approx(si)


def test_encoders_from_the_firmware_parameters():
    from gyrocart.device.units import Encoders
    enc = Encoders.from_params({"tilt_cpr": 7200, "gimbal_cpr": 2000, "gimbal_gear": 5.8984375})
    assert enc.tilt_from_firmware and enc.tilt_deg(20) == 1.0
    assert enc.gimbal_cpr == 11796.875 and abs(enc.gimbal_deg(11796.875 / 4) - 90.0) < 1e-12
    assert Encoders.from_params({"tilt_cpr": 3600, "gimbal_cpr": 500}).tilt_deg(10) == 1.0
    old = Encoders.from_params({"gimbal_cpr": 2000, "gimbal_gear": 5.9})   # no tilt_cpr
    assert not old.tilt_from_firmware and old.tilt_cpr == 7200


def test_gain_scales_of_the_cart_file_give_the_firmware_defaults():
    """The model's LQR design for the scaled cart with alpha at most 10 deg (the
    rest against the gearhead's friction), converted for the default encoders, is the
    firmware's default k_alpha, c_alpha, k_phi (raw, in firmware/logic/param_table.h,
    converted by the firmware's authors)."""
    import math
    import re
    from gyrocart.device.units import Encoders
    from gyrocart.tool import model_link
    root = ROOT
    m = model_link.load()
    cart = m.cart.load_cart(os.path.join(root, "host", "gyrocart", "data", "scaled-cart.toml"))
    enc = Encoders.from_params({"tilt_cpr": 7200, "gimbal_cpr": 2000, "gimbal_gear": 1510 / 256})
    scales, warnings = model_link.gain_scales(m, cart, enc, 1000)
    assert warnings == []
    si, _ = model_link.design(m, cart, "lqr")        # design's default weights: alpha at most 10 deg
    fw = scales.to_firmware(*si)
    table = open(os.path.join(root, "firmware", "logic", "param_table.h")).read()
    default = {n: (int(d), int(q)) for n, d, q in re.findall(
        r'X\(\s*\w+\s*,\s*"(\w+)",[^,]+,[^,]+,[^,]+,[^,]+,\s*(-?\d+),\s*(\d+)\s*,\s*(?:LIVE|IDLE)\s*\)',
        table)}
    for name in ("k_alpha", "c_alpha", "k_phi", "k_phidot"):
        raw, q = default[name]
        assert round(fw[name] * 2 ** q) == raw, name
    # a cart file that disagrees with the firmware's encoders is reported
    _, warnings = model_link.gain_scales(m, cart, Encoders.from_params(
        {"tilt_cpr": 3600, "gimbal_cpr": 2000, "gimbal_gear": 1510 / 256}), 1000)
    assert len(warnings) == 1 and "tilt encoder" in warnings[0]


def test_scales_for_a_cart_file_alone():
    """scales_for(cart) uses the cart file's own encoders (7200 tilt, 11800
    gimbal counts/rev) and its motor and bridge (docs/model.md's figures)."""
    from gyrocart.tool import model_link
    root = ROOT
    m = model_link.load()
    cart = m.cart.load_cart(os.path.join(root, "host", "gyrocart", "data", "scaled-cart.toml"))
    s = model_link.scales_for(cart)
    assert s.rad_per_tilt_count == 2 * math.pi / 7200 and s.rad_per_gimbal_count == 2 * math.pi / 11800
    assert abs(s.torque_per_duty - 1.284e-3) < 1e-6 and abs(s.motor_damping - 0.0107) < 1e-4
