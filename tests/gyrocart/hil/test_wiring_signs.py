"""Each wiring mistake of a scenario's [wiring] section reverses its own part and no
other (gyrocart.hil.coupling): one flag at a time, the sign of every encoder (tilt,
gimbal, tachometer) and of both motors as the plant sees them.

Without this, a flag wired to the wrong part in the coupling (say the tilt encoder's
sign following the gimbal's flag) shows only in the bring-up session tests, minutes
later; here it takes a fraction of a second.
"""

import pytest

from gyrocart.hil import harness as H
from gyrocart.hil.coupling import AS_DESIGNED, Encoders, Wiring, bridge_from
from gyrocart.model.cart import load_cart

PARTS = ("tilt_encoder", "gimbal_encoder", "gimbal_motor", "flywheel_motor")
TOP = 799                       # a PWM period of 800 timer counts


def step_out(pins, gimbal_high, wheel_high):
    """A harness StepOut with only the bridge fields that bridge_from reads."""
    return H.StepOut(dead=False, cycle=0, resets=0, flags=0, pins=pins, pwm_top=TOP,
                     gimbal_high=gimbal_high, wheel_high=wheel_high, gimbal_high_sum=0,
                     wheel_high_sum=0, n_duty_samples=0, uart=b"", watch=None)


def sign(x):
    return (x > 0) - (x < 0)


def signs(wiring):
    """{part: +1 or -1}: the direction each encoder counts for a positive move, and
    the direction each motor turns for a positive command, as wired."""
    cart = load_cart()
    enc = Encoders(cart, wiring)
    d = 0.01                    # rad: many counts on every encoder
    forward = H.PIN_GIMBAL_DIR | H.PIN_WHEEL_DIR
    b = bridge_from(step_out(forward, 200, 400), wiring)
    return {"tilt_encoder": sign(enc.tilt(d) - enc.tilt(0.0)),
            "gimbal_encoder": sign(enc.gimbal(d) - enc.gimbal(0.0)),
            "tachometer": sign(enc.tach(d) - enc.tach(0.0)),
            "gimbal_motor": sign(b.gimbal_duty),
            "flywheel_motor": sign(b.wheel_duty)}


def test_the_parts_are_the_slots_of_wiring():
    assert set(Wiring.__slots__) == set(PARTS)


def test_as_designed_every_sign_is_positive():
    assert signs(AS_DESIGNED) == dict.fromkeys(PARTS + ("tachometer",), 1)
    assert signs(Wiring.from_scenario({})) == signs(AS_DESIGNED)


@pytest.mark.parametrize("part", PARTS)
def test_one_reversal_flips_its_own_part_only(part):
    """Through the scenario's key (reverse_<part>) as the runner reads it."""
    wiring = Wiring.from_scenario({"reverse_" + part: True})
    assert wiring.reversed() == [part]
    want = dict.fromkeys(PARTS + ("tachometer",), 1)
    want[part] = -1
    assert signs(wiring) == want


@pytest.mark.parametrize("part", PARTS)
def test_a_reversal_keeps_the_index_and_the_brakes(part):
    """A swapped encoder still reads 0 at its index angle; a swapped motor's bridge
    still brakes when braked, and idles at zero duty."""
    cart = load_cart()
    wiring = Wiring(**{part: True})
    enc = Encoders(cart, wiring)
    assert enc.tilt(-cart.tilt_offset) == 0.0 and enc.gimbal(-cart.gimbal_offset) == 0.0
    braked = bridge_from(step_out(H.PIN_GIMBAL_BRAKE | H.PIN_WHEEL_BRAKE, 0, 0), wiring)
    assert braked.gimbal_brake and braked.wheel_brake
    assert braked.gimbal_duty == 0.0 and braked.wheel_duty == 0.0
    # the DIR pin low turns each motor the other way, reversed or not
    fwd = bridge_from(step_out(H.PIN_GIMBAL_DIR | H.PIN_WHEEL_DIR, 200, 400), wiring)
    back = bridge_from(step_out(0, 200, 400), wiring)
    assert (back.gimbal_duty, back.wheel_duty) == (-fwd.gimbal_duty, -fwd.wheel_duty)
    assert abs(fwd.gimbal_duty) == 200 / (TOP + 1) and abs(fwd.wheel_duty) == 400 / (TOP + 1)
