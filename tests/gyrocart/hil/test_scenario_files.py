"""Scenario files: every shipped one loads; every kind of mistake is one line naming file and key."""

import pytest

from gyrocart.errors import InputFileError
from gyrocart.hil import scenario as S
from gyrocart.hil.fwparams import load_table

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

GOOD = """
name = "t"
duration = 1.0
[initial]
phi_deg = 2.0
alpha_deg = 25.0
"""


@pytest.fixture(scope="module")
def table(fw_elf):
    return load_table(fw_elf)


def load(tmp_path, text, table, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return S.load_scenario(str(p), None, table)


REQUIRED_NAMES = {"balance", "push", "turn", "incline", "offset_load", "double_gyro", "spinup", "unstable"}


def test_the_required_scenarios_exist_and_load(root, table):
    names = set(S.list_scenarios(str(root)))
    assert REQUIRED_NAMES <= names
    for n in names:
        s = S.load_scenario(n, str(root), table)
        s.make_cart()           # the cart file and the track/load changes are valid too


def test_defaults_and_units(tmp_path, table):
    s = load(tmp_path, GOOD, table)
    assert s.initial["phi"] == pytest.approx(0.0349065850)
    assert s.initial["flywheel"] == "at_speed"
    assert s.criteria["final_state"] == "balancing"
    assert s.firmware["arm"] is True


@pytest.mark.parametrize("text, key, words", [
    (GOOD + "colour = 1\n", "colour", "unknown key"),
    (GOOD.replace('name = "t"\n', ""), "name", "missing key"),
    (GOOD.replace("alpha_deg = 25.0\n", ""), "initial.alpha_deg", "missing key"),
    (GOOD.replace("duration = 1.0", 'duration = "long"'), "duration", "must be a number"),
    (GOOD.replace("duration = 1.0", "duration = -1.0"), "duration", "must be positive"),
    (GOOD + "[track]\nspeed = 1\n", "track.speed", "unknown key"),
    (GOOD + '[initial2]\nx = 1\n', "initial2", "unknown key"),
    (GOOD.replace('name = "t"', 'name = "t"\ncart = "nowhere.toml"'), "cart", "no such cart file"),
    (GOOD + "[firmware]\nparams = { k_alfa = 3 }\n", "firmware.params.k_alfa", "no such firmware parameter"),
    (GOOD + "[firmware]\nparams = { duty_max = 900 }\n", "firmware.params.duty_max", "outside [0, 799]"),
    (GOOD + "[firmware]\nparams = { k_alpha = 1.5 }\n", "firmware.params.k_alpha", "whole number"),
    (GOOD + "[[fault]]\nt = 1.0\nkind = \"gremlin\"\n", "fault[0].kind", "must be one of"),
    (GOOD + "[[disturbance]]\nt = 1.0\nforce_n = 2.0\n", "disturbance[0].duration", "missing key"),
    (GOOD + "[criteria]\nfinal_state = \"upright\"\n", "criteria.final_state", "must be one of"),
    (GOOD + "[[serial]]\nt = 1.0\nsend = \"params\"\n", "serial[0].params", "needs a params table"),
    ('name = "t"\nduration = 1.0\ninitial = 3\n', "initial", "must be a table"),
    ("name = \n", "", "not valid TOML"),
    (GOOD + "hold_s = 0.1\n", "initial.hold_s", "at least 0.15 s"),
    (GOOD + "[gains]\nK_alpha = -0.1\nC_alpha = 0.05\n", "gains.K_phi", "missing key"),
    (GOOD + "[gains]\nK_alpha = -0.1\nC_alpha = 0.05\nK_phi = 1.0\nK_beta = 1\n", "gains.K_beta",
     "unknown key"),
    (GOOD + "[gains]\nK_alpha = -900.0\nC_alpha = 0.05\nK_phi = 1.0\n", "gains.K_alpha",
     "outside [-32768, 32767]"),
    (GOOD + "[firmware]\nparams = { k_phi = 10 }\n[gains]\nK_alpha = -0.1\nC_alpha = 0.05\nK_phi = 1.0\n",
     "firmware.params.k_phi", "given twice"),
    # physical ranges: where the cart cannot be, what the noise cannot be seeded with
    (GOOD.replace("phi_deg = 2.0", "phi_deg = 1000.0"), "initial.phi_deg", "beyond the ground"),
    (GOOD.replace("alpha_deg = 25.0", "alpha_deg = 400.0"), "initial.alpha_deg", "-180 .. 180"),
    (GOOD + "[[fault]]\nt = 1.0\nkind = \"tilt_encoder_jump\"\ncounts = 2.5\n", "fault[0].counts",
     "whole number"),
    (GOOD.replace("duration = 1.0", "duration = 1.0\nseed = -1"), "seed", "0 .. 2^63-1"),
    (GOOD + "[track]\nincline_deg = 95.0\n", "track.incline_deg", "less than vertical"),
    (GOOD + "[load]\nmass_kg = 1e308\n", "load.mass_kg", "range a cart can have"),
    (GOOD + "[plant]\nground_deg = 120.0\n", "plant.ground_deg", "less than 90"),
])
def test_bad_file_is_one_line_naming_file_and_key(tmp_path, table, text, key, words):
    with pytest.raises(InputFileError) as e:
        load(tmp_path, text, table, "bad.toml")
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith(str(tmp_path / "bad.toml") + ": ")
    assert key in msg and words in msg


def test_firmware_speeds_that_disagree_with_the_cart_file_are_refused(tmp_path, table):
    """The cart file is the one source of the flywheel speed: a 3500 rpm cart under the
    firmware's default 5000 rpm set point (the wheel would be spun to 5000 without a word),
    and wheel_rpm 3500 under the default wheel_arm 4000 (stuck in SPINUP, the cart falls),
    are each one line; the speeds by the rule (wheel_arm 0.8 wheel_rpm) load."""
    from gyrocart.model.cart import SCALED_CART
    text = open(SCALED_CART).read()
    assert text.count("Omega_rpm = 5000.0") == 1
    (tmp_path / "slow.toml").write_text(text.replace("Omega_rpm = 5000.0", "Omega_rpm = 3500.0"))
    slow = GOOD.replace('name = "t"', 'name = "t"\ncart = "slow.toml"')
    for extra, key, words in (
            ("", "firmware.params.wheel_rpm", "wheel_rpm 5000 is not the cart file's flywheel speed 3500 rpm"),
            ("[firmware]\nparams = { wheel_rpm = 3500 }\n", "firmware.params.wheel_arm",
             "wheel_arm 4000 is not at least 100 rpm below wheel_rpm 3500: the flywheel would never arm")):
        with pytest.raises(InputFileError) as e:
            load(tmp_path, slow + extra, table, "bad.toml")
        msg = str(e.value)
        assert "\n" not in msg and msg.startswith(str(tmp_path / "bad.toml") + ": " + key) and words in msg
    with pytest.raises(InputFileError, match="wheel_rpm 3500 is not the cart file's flywheel speed 5000"):
        load(tmp_path, GOOD + "[firmware]\nparams = { wheel_rpm = 3500, wheel_arm = 2800 }\n", table)
    s = load(tmp_path, slow + "[firmware]\nparams = { wheel_rpm = 3500, wheel_arm = 2800 }\n", table)
    assert s.firmware["params"]["wheel_rpm"] == 3500
    # the runner checks again against the firmware that runs it (its own defaults)
    S.check_params(s, table, "gyrocart.elf")
    with pytest.raises(InputFileError, match="wheel_rpm"):
        S.check_params(s.with_(firmware=dict(s.firmware, params={})), table, "gyrocart.elf")


def test_whole_fault_counts_written_as_floats_still_load(tmp_path, table):
    s = load(tmp_path, GOOD + "[[fault]]\nt = 1.0\nkind = \"tilt_encoder_jump\"\ncounts = -2.0\n", table)
    assert s.faults[0]["counts"] == -2 and isinstance(s.faults[0]["counts"], int)


def test_si_gains_become_firmware_units(tmp_path, table):
    """The LQR gains of the shipped scenarios, by hand: k = K g / tau * 2^Q with g = 2 pi /
    11800 rad per gimbal count, t = 2 pi / 7200 per tilt count, tau = 1.28393e-3 N m per duty
    step, C_m = 0.0106988 N m s/rad, 1000 ticks/s; Q12, Q6, Q12."""
    s = load(tmp_path, GOOD + "[gains]\nK_alpha = -0.1434\nC_alpha = 0.05578\nK_phi = 3.1765\n", table)
    p = s.firmware["params"]
    assert (p["k_alpha"], p["c_alpha"], p["k_phi"], p["k_phidot"]) == (-244, 1197, 8843, 0)


def test_missing_scenario_file(tmp_path, table):
    with pytest.raises(InputFileError, match="no such scenario file"):
        S.load_scenario(str(tmp_path / "nope.toml"), None, table)


def test_scenario_by_name_resolves_in_hil_scenarios(root):
    assert S.find_scenario("balance", str(root)) == str(root / "hil" / "scenarios" / "balance.toml")


def test_si_compensation_becomes_firmware_units(tmp_path, table):
    """[compensation] by hand: duty = N m / tau (tau = 1.28393e-3 N m per step), Q4;
    counts/tick = (rad/s) / (g 1000) with g = 2 pi / 11800, Q12; viscous = N m s/rad x g x
    1000 / tau, Q6 (no C_m); the inverse gives the SI values back to the raw steps."""
    from gyrocart.hil.gains import compensation_from_raw
    from gyrocart.model.cart import load_cart
    s = load(tmp_path, GOOD + "[compensation]\ncoulomb = 0.02065\nwidth = 0.05\nviscous = 0.001\n"
             "dither = 0.2\ndither_ticks = 7\n", table)
    p = s.firmware["params"]
    raw = {n: p[n] for n in ("ff_coulomb", "ff_width", "ff_viscous", "dither", "dither_ticks")}
    assert raw == {"ff_coulomb": 257, "ff_width": 385, "ff_viscous": 27, "dither": 2492, "dither_ticks": 7}
    back = compensation_from_raw(load_cart(), raw, table)
    assert back.coulomb == pytest.approx(0.02065, abs=1.284e-3 / 32)
    assert back.width == pytest.approx(0.05, abs=0.533 / 8192)
    assert back.dither == pytest.approx(0.2, abs=1.284e-3 / 32) and back.dither_ticks == 7
    # an empty [compensation] is none
    s = load(tmp_path, GOOD + "[compensation]\n", table)
    assert all(s.firmware["params"][n] == 0 for n in ("ff_coulomb", "ff_viscous", "dither"))


def test_si_observer_becomes_firmware_units(tmp_path, table):
    """The observer's [compensation] fields and its model from the cart file, by hand
    (scaled cart: k5 = 1.08976e-3 N m s^2/rad, C_m = 1.06988e-2 N m s/rad, H = 0.277426 N m s
    at 5000 rpm, g = 2 pi / 11800 rad per gimbal count, t = 2 pi / 7200 per tilt count, 1000
    ticks/s, tau = 1.28393e-3 N m per duty step): obs_k5 = k5 g 1000^2 / tau = 451.9 duty per
    (count/tick^2), Q4; obs_cm = C_m g 1000 / tau = 4.437, Q4; obs_h = H t 1000 / tau =
    188.6, Q4; obs_max = 0.2 N m / tau = 155.8 duty, Q4; obs_hz as it is.  Without the
    observer fields it is off, its model still the cart's."""
    s = load(tmp_path, GOOD + "[compensation]\nobserver_hz = 160\nobserver_max = 0.2\n", table)
    p = s.firmware["params"]
    assert {n: p[n] for n in ("obs_hz", "obs_k5", "obs_cm", "obs_h", "obs_max")} == \
        {"obs_hz": 160, "obs_k5": 7231, "obs_cm": 71, "obs_h": 3017, "obs_max": 2492}
    assert p["dither"] == 0
    s = load(tmp_path, GOOD + "[compensation]\ndither = 0.2\n", table)
    assert s.firmware["params"]["obs_hz"] == 0 and s.firmware["params"]["obs_k5"] == 7231


def test_firmware_defaults_are_the_shipped_carts_compensation(table, root):
    """The firmware's compensation defaults (ff_*, dither*, obs_*) are the conversion of
    model.compensation.FIRMWARE_DEFAULT (the disturbance observer at 160 Hz, limited to 0.2 N m,
    its model the cart's; no dither) for the shipped cart file, and the default balance scenario
    states the same."""
    from gyrocart.hil.gains import compensation_to_raw
    from gyrocart.model.cart import load_cart
    from gyrocart.model.compensation import FIRMWARE_DEFAULT
    want = compensation_to_raw(load_cart(), FIRMWARE_DEFAULT, table)
    assert {n: table[n].default for n in want} == want
    assert want["obs_hz"] == 160 and want["obs_max"] == 2492 and want["obs_k5"] == 7231
    assert want["dither"] == 0 and want["ff_coulomb"] == 0 and want["ff_viscous"] == 0
    scn = S.load_scenario("balance", str(root), table)
    assert {n: scn.firmware["params"][n] for n in want} == want


@pytest.mark.parametrize("text,match", [
    ("[compensation]\nobserver_hz = 160.5\n", r"compensation: .*observer_hz must be a whole number"),
    ("[compensation]\nobserver_hz = 600\n", r"compensation: .*observer_hz must be a whole number of Hz from 0"),
    ("[compensation]\nobserver_max = -1\n", r"compensation\.observer_max: must not be negative"),
    ("[compensation]\ndither = -0.1\n", r"compensation\.dither: must not be negative"),
    ("[compensation]\nwidth = 0\n", r"compensation\.width: must be positive"),
    ("[compensation]\ndither_ticks = 2.5\n", r"compensation\.dither_ticks: must be a whole number"),
    ("[compensation]\nbogus = 1\n", r"compensation\.bogus: unknown key"),
    ("[compensation]\ndither = 20.0\n", r"compensation\.dither: 20 is .* outside"),
    ("[compensation]\ndither = 0.1\n[firmware]\nparams = { dither = 5 }\n", r"dither: given twice"),
    ("[cart_override.gimbal_motor]\nbogus = 1.0\n", r"cart_override\.gimbal_motor\.bogus: the cart file has no key"),
    ("[cart_override.nosuch]\nx = 1.0\n", r"cart_override\.nosuch: the cart file has no section"),
    ("[cart_override.gimbal_motor]\ntau_c = \"a\"\n", r"cart_override\.gimbal_motor\.tau_c: must be a number"),
    ("[cart_override.gimbal_motor]\ntau_c = -1.0\n", r"tau_c"),
])
def test_bad_compensation_or_override_is_one_line(tmp_path, table, text, match):
    with pytest.raises(InputFileError, match=match) as e:
        load(tmp_path, GOOD + text, table)
    assert "\n" not in str(e.value)


def test_cart_override_changes_the_plant_not_the_design(tmp_path, table):
    plain = load(tmp_path, GOOD + "[gains]\nK_alpha = -0.3\nC_alpha = 0.05\nK_phi = 3.0\n", table)
    s = load(tmp_path, GOOD + "[gains]\nK_alpha = -0.3\nC_alpha = 0.05\nK_phi = 3.0\n"
             "[cart_override.gimbal_motor]\ntau_c = 7.0e-3\nomega_c = 0.03\nR = 4.4\n", table)
    m = s.make_cart().gimbal_motor
    assert (m.tau_c, m.omega_c, m.R) == (7.0e-3, 0.03, 4.4)
    assert plain.make_cart().gimbal_motor.tau_c == 3.5e-3
    # the gains were converted with the cart file as written (R is in the torque per step)
    assert s.firmware["params"] == plain.firmware["params"]
