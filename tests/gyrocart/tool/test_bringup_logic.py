"""What bring-up concludes from its readings (gyrocart.tool.bringup_logic), for both
signs in force, so a reading taken with a wrong sign already set is undone right."""

import pytest

from gyrocart.tool import bringup_logic as L

PER_DEG = 20.0          # tilt: 7200 counts/rev


@pytest.mark.parametrize("sign_in_force", [1, -1])
@pytest.mark.parametrize("wired", [1, -1])
def test_tilt_sign_and_trim(sign_in_force, wired):
    # the physical cart: the index sits 0.5 deg right of upright; the encoder counts
    # `wired` per count of real right tilt; the firmware reads sign*(raw - ref) + trim
    trim_in_force = 7
    def reading(deg):
        raw_minus_ref = wired * (deg - 0.5) * PER_DEG
        return sign_in_force * raw_minus_ref + trim_in_force
    f = L.tilt(reading(0.0), reading(10.0), sign_in_force, trim_in_force, PER_DEG, True)
    assert f.ok and f.values["tilt_sign"] == wired
    # with the new values, upright reads 0 and right tilt reads positive
    new = lambda deg: f.values["tilt_sign"] * wired * (deg - 0.5) * PER_DEG + f.values["tilt_trim"]
    assert new(0.0) == pytest.approx(0.0, abs=0.5) and new(10.0) > 0


def test_tilt_without_index_keeps_the_trim_and_small_moves_fail():
    f = L.tilt(0.0, -200.0, 1, 3, PER_DEG, False)
    assert f.ok and f.values == {"tilt_sign": -1}
    assert not L.tilt(0.0, 40.0, 1, 0, PER_DEG, True).ok          # 2 deg: not a deliberate tilt
    far = L.tilt(-250.0, -50.0, 1, 0, PER_DEG, True)               # index 12.5 deg off upright
    assert not far.ok and "beyond tilt_trim" in far.message


def test_gimbal_and_motor_signs():
    per = 11800 / 360.0
    assert L.gimbal(10, 10 + 20 * per, 1, per).values == {"gimbal_sign": 1}
    assert L.gimbal(10, 10 - 20 * per, 1, per).values == {"gimbal_sign": -1}
    assert L.gimbal(10, 10 - 20 * per, -1, per).values == {"gimbal_sign": 1}
    assert not L.gimbal(0, 2 * per, 1, per).ok
    # motor: a positive pulse read as alpha going down with the right gimbal sign: reversed
    assert L.motor(-10 * per, 60, 1, 1, 1, per).values == {"gmotor_sign": -1}
    # ... but read with a wrong gimbal sign in force, going down means going up: right
    assert L.motor(-10 * per, 60, 1, -1, 1, per).values == {"gmotor_sign": 1}
    assert L.motor(10 * per, -60, -1, 1, 1, per).values == {"gmotor_sign": 1}
    assert not L.motor(0.5 * per, 60, 1, 1, 1, per).ok


def test_flywheel():
    assert L.wheel_speed(0, 4003, 1, False).values == {"wheel_sign": 1}
    assert L.wheel_speed(-3900, 0, 1, True).values == {"wheel_sign": -1}
    assert not L.wheel_speed(0, 0, 1, True).ok
    assert L.wheel_direction(True, -1).values == {"wmotor_sign": -1}
    assert L.wheel_direction(False, 1).values == {"wmotor_sign": -1}


def test_gyroscope_check():
    # a right tilt swings the top of the flywheel forward exactly when Omega > 0
    assert L.wheel_gyro(2.0, 20.0, 1).values == {"wmotor_sign": 1}
    assert L.wheel_gyro(2.0, -20.0, 1).values == {"wmotor_sign": -1}
    assert L.wheel_gyro(-2.0, 20.0, 1).values == {"wmotor_sign": -1}      # tilted left instead
    assert L.wheel_gyro(2.0, -20.0, -1).values == {"wmotor_sign": 1}
    assert not L.wheel_gyro(0.5, 20.0, 1).ok and not L.wheel_gyro(2.0, 0.2, 1).ok
