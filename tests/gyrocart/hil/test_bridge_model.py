"""The LMD18201 as the HIL models it (coupling.py): the data sheet's truth table for every
PWM/DIRECTION/BRAKE combination, stated here once, against the same path a run takes
(harness reply -> bridge_from -> the plant's averaged winding law, the one winding law); the current limit and the thermal flag
(BridgeMonitor); and the start-up time decoded from the fuse bytes (fuses.py)."""

import math

import pytest

from gyrocart.hil import coupling as C
from gyrocart.hil import fuses
from gyrocart.hil import harness as H
from gyrocart.model.cart import SCALED_CART, load_cart
from gyrocart.model.motor import winding_current
from gyrocart.model.plant import Plant

from hilsim_fixtures import ROOT

CART = load_cart(SCALED_CART)

# LMD18201 data sheet (SNVS092), Table 1 "Logic Truth Table": (PWM, DIR, BRAKE) -> switches on
DATASHEET = {
    (1, 1, 0): {"source1", "sink2"},
    (1, 0, 0): {"sink1", "source2"},
    (0, 1, 0): {"source1", "source2"},
    (0, 0, 0): {"source1", "source2"},
    (1, 1, 1): {"source1", "source2"},
    (1, 0, 1): {"sink1", "sink2"},
    (0, 1, 1): set(),
    (0, 0, 1): set(),
}


def mode(on):
    """What the switches that are on do to the winding: "drive+" (OUTPUT 1 -> OUTPUT 2),
    "drive-", "short" (both sources or both sinks) or "coast" (none)."""
    if not on:
        return "coast"
    if on in ({"source1", "source2"}, {"sink1", "sink2"}):
        return "short"
    return {frozenset(("source1", "sink2")): "drive+", frozenset(("sink1", "source2")): "drive-"}[frozenset(on)]


def reply(pwm, direction, brake, top=799):
    """A harness reply with the gimbal and wheel bridges both at these logic levels."""
    pins = (H.PIN_GIMBAL_DIR | H.PIN_WHEEL_DIR if direction else 0) | \
           (H.PIN_GIMBAL_BRAKE | H.PIN_WHEEL_BRAKE if brake else 0)
    high = top + 1 if pwm else 0
    return H.StepOut(False, 0, 0, 0, pins, top, high, high, 0, 0, 0, (), b"")


@pytest.mark.parametrize("pwm,direction,brake", sorted(DATASHEET))
def test_every_input_combination_follows_the_truth_table(pwm, direction, brake):
    want_mode = mode(DATASHEET[(pwm, direction, brake)])
    # the winding law a run uses, for those pins held for a whole step
    br = C.bridge_from(reply(pwm, direction, brake))
    m, b = CART.wheel_motor, CART.bridge
    rt = m.R + 2 * b.R_ds_on
    for emf in (-9.0, 0.0, 4.0, 15.0):          # |emf| < V_s: a coasting winding carries nothing
        i = winding_current(br.wheel_duty, br.wheel_brake, emf, m, b)
        want = {"drive+": (b.V_s - emf) / rt, "drive-": (-b.V_s - emf) / rt,
                "short": -emf / rt, "coast": 0.0}[want_mode]
        assert i == pytest.approx(want, abs=1e-12), (want_mode, emf)
    assert br.gimbal_duty == br.wheel_duty and br.gimbal_brake == br.wheel_brake


def test_the_start_up_state_of_main_brakes_and_coast_is_brake_high_pwm_low():
    # PWM = 0, BRAKE = 0 (what a bridge sees from pins driven low) shorts the winding:
    # at 5000 rpm that is K_e w / R_t, beyond the 3 A continuous rating
    m, b = CART.wheel_motor, CART.bridge
    emf = m.K_e * 5000 * math.pi / 30
    br = C.bridge_from(reply(0, 0, 0))
    assert abs(winding_current(br.wheel_duty, br.wheel_brake, emf, m, b)) > b.I_continuous
    br = C.bridge_from(reply(0, 0, 1))
    assert winding_current(br.wheel_duty, br.wheel_brake, emf, m, b) == 0.0


def test_current_limit_turns_the_outputs_off_and_pulls_the_flag_low():
    mon = C.BridgeMonitor(CART)
    plant = Plant(CART, Omega=5000 * math.pi / 30)
    # full reverse drive against 5000 rpm: (V_s + emf) / R_t > 10 A
    rev = C.Bridge(0.0, False, -1.0, False)
    assert mon.limit(plant, rev) == (False, True)
    ev = []
    lv = mon.after(0.0, 1e-3, 0.0, -11.0, ev)
    assert lv == H.LVL_GIMBAL_THERMAL, "the wheel bridge's flag is low in a current-limit step"
    assert mon.limit(plant, C.Bridge(0.0, False, 1.0, False)) == (False, False)
    assert mon.after(1e-3, 1e-3, 0.0, 0.5, ev) == H.LVL_GIMBAL_THERMAL | H.LVL_WHEEL_THERMAL
    s = mon.summary()
    assert s["current_limit_trips"] == {"gimbal": 0, "wheel": 1}
    assert s["max_current_a"]["wheel"] == 11.0 and s["over_rating_s"]["wheel"] == pytest.approx(1e-3)
    assert any("current limit" in t for _, t in ev)


def test_continuous_rating_settles_at_the_flag_and_more_trips_it():
    mon = C.BridgeMonitor(CART)
    ev = []
    i = CART.bridge.I_continuous
    for _ in range(int(10 * C.THERMAL_TAU_S / 0.01)):      # ten time constants at the rating
        lv = mon.after(0.0, 0.01, i, 0.0, ev)
    assert lv & H.LVL_GIMBAL_THERMAL, "at the rating the junction stays (just) below the flag"
    assert mon.temp[0] == pytest.approx(C.T_FLAG, abs=0.01)
    for _ in range(int(C.THERMAL_TAU_S / 0.01)):
        lv = mon.after(0.0, 0.01, 1.2 * i, 0.0, ev)
    assert not lv & H.LVL_GIMBAL_THERMAL
    assert mon.summary()["thermal_flag_s"]["gimbal"] > 0
    # past the shutdown temperature the outputs are off
    mon.temp[0] = C.T_SHUTDOWN
    assert mon.limit(Plant(CART), C.Bridge(0.5, False, 0.0, False))[0]


def test_start_up_times_decode_as_the_data_sheet_tables():
    # CKSEL = 1111 (crystal); SUT 11: 16K CK + 64K watchdog cycles, SUT 01: 16K CK only
    assert fuses.startup(0x3F) == (16384, 65536)
    assert fuses.startup(0x2F) == (16384, 4096)
    assert fuses.startup(0x1F) == (16384, 0)
    assert fuses.startup(0x0F) == (1024, 65536)
    assert fuses.reset_hold_s(0x3F, 16e6) == pytest.approx(0.065536 + 0.001024)
    assert fuses.reset_hold_s(0x1F, 16e6) == pytest.approx(0.001024)
    with pytest.raises(ValueError, match="not a crystal"):
        fuses.startup(0x31)           # CKSEL 0001: external clock, not decoded


def test_the_runner_holds_the_mcu_for_what_fuses_mk_selects(tmp_path):
    from gyrocart.errors import InputFileError
    from gyrocart.hil.runner import F_CPU, Runner
    path = ROOT / "firmware" / "fuses.mk"
    lf = fuses.read_fuses(path)["LFUSE"]
    want = round(fuses.reset_hold_s(lf, F_CPU) * F_CPU)
    assert fuses.reset_hold_cycles(path, F_CPU) == want
    from types import SimpleNamespace
    assert Runner(SimpleNamespace(duration=1.0), "x.elf").reset_hold == want
    bad = tmp_path / "fuses.mk"
    bad.write_text("LFUSE := 0x3F\nHFUSE := 0xC7\n")
    with pytest.raises(InputFileError, match="EFUSE"):
        fuses.read_fuses(bad)


def test_the_limit_trips_where_the_plant_s_winding_law_reaches_the_limit():
    # one winding law: BridgeMonitor.limit asks the plant (Plant._current), so it trips
    # exactly where the current the plant will carry reaches I_LIMIT
    m = CART.wheel_motor
    seen = set()
    for rpm in (0, 2000, 5000, 8000, -5000):
        plant = Plant(CART, Omega=rpm * math.pi / 30)
        for duty in (-1.5, -1.0, -0.3, 0.0, 0.7, 1.0, 2.0):
            for brake in (False, True):
                mon = C.BridgeMonitor(CART)
                want = abs(plant._current(duty, brake, m, m.K_e * plant.Omega)) >= C.I_LIMIT
                assert mon.limit(plant, C.Bridge(0.0, False, duty, brake)) == (False, want), (rpm, duty, brake)
                seen.add(want)
    assert seen == {False, True}


def test_the_sense_path_is_board_h_s_shunt_and_gain(tmp_path):
    from gyrocart.errors import InputFileError
    from gyrocart.hil import board
    mohm, gain = board.define("BOARD_SENSE_MOHM"), board.define("BOARD_SENSE_GAIN")
    assert C.SENSE_MV_PER_A == mohm * gain
    assert C.sense_mv(1.5) == int(1.5 * mohm * gain)
    f = tmp_path / "board.h"
    f.write_text("#define BOARD_SENSE_MOHM 50u\n#define BOARD_SENSE_GAIN 20\n")
    assert board.sense_mv_per_a(f) == 1000
    f.write_text("#define BOARD_SENSE_GAIN 20\n")
    with pytest.raises(InputFileError, match="BOARD_SENSE_MOHM"):
        board.sense_mv_per_a(f)


def test_firmware_constants_are_read_by_name_from_their_headers(tmp_path):
    """board.define, the one reader of the firmware's #defines outside firmware/tools:
    decimal or hex, a u/UL suffix, parentheses; a header relative to firmware/."""
    from gyrocart.errors import InputFileError
    from gyrocart.hil import board
    f = tmp_path / "x.h"
    f.write_text("#define A 12u\n#define AB 0x0200u  /* bit */\n  #  define C (7UL)\n"
                 "#define D 3.5\n#define E A\n#define F_X 9\n")
    assert (board.define("A", f), board.define("AB", f), board.define("C", f), board.define("F_X", f)) == \
        (12, 0x200, 7, 9)
    for name in ("D", "E", "F", "B"):        # not an integer, not a literal, only a prefix, absent
        with pytest.raises(InputFileError, match="no integer #define %s" % name):
            board.define(name, f)
    with pytest.raises(InputFileError, match="nope.h"):
        board.define("A", tmp_path / "nope.h")
    # relative to firmware/: the same file the firmware's build includes
    text = (ROOT / "firmware" / "logic" / "supervisor.h").read_text()
    assert "#define SUP_F_RESET          0x0200u" in text
    assert board.define("SUP_F_RESET", "logic/supervisor.h") == 0x0200
