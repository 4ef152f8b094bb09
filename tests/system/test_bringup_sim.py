"""`gyrocart bringup` end to end on the simulated cart wired wrongly on purpose.

For each reversal (tilt encoder, gimbal encoder, gimbal motor, flywheel motor) the
simulated cart runs on a pty with a hand channel (`gyrocart sim --pty --hand`, the
scenario's [wiring] section reverses the part), and a scripted person
(bringup_bench.run_bringup) does what the prompts say.  Then:
  - bringup found that reversal and only that one, wrote it, read it back and saved it
    to the (simulated) EEPROM; the session log holds the write;
  - the same miswired cart balances in a HIL run that boots from that EEPROM;
  - and, so that this can fail, the same miswired cart with the EEPROM as it was
    (blank: the default signs) does NOT balance.
The tilt case also has its index 0.57 deg off upright: bringup must find the trim.
The flywheel's direction is found by the gyroscope check alone (the scripted person
cannot tell by eye); on the correctly wired cart the person looks, and both must
agree.  A correctly wired cart gets no change at all.  The firmware's MOTOR_TEST is also
checked here on the real firmware image: bounded, ended by itself, refused while
balancing.
"""

import math
import os
import re

import pytest

import bringup_bench as B
from gyrocart.device import Cart
from gyrocart.device.errors import DeviceRefused, ParameterError

ELF = os.path.join(B.ROOT, "firmware", "build", "gyrocart.elf")
HIL = os.path.join(B.ROOT, "hil", "build", "gyrocart-hil")
TILT_OFFSET = -0.01        # rad: the index sits at +0.57 deg (the hold's move crosses it)
TILT_CPR = 7200

pytestmark = pytest.mark.skipif(not (os.path.exists(ELF) and os.path.exists(HIL)),
                                reason="needs the firmware and the HIL harness (make firmware hil)")

# reversal -> the parameter bringup must change, and to what
EXPECTED = {
    "tilt_encoder": {"tilt_sign": -1},
    "gimbal_encoder": {"gimbal_sign": -1},
    "gimbal_motor": {"gmotor_sign": -1},
    "flywheel_motor": {"wmotor_sign": -1},
}


def written(log_text):
    """{name: value} of the PARAM_SET bringup logged (empty if none)."""
    m = re.search(r"PARAM_SET (\{[^}]*\}); read back (\{[^}]*\})", log_text)
    if not m:
        return {}
    import ast
    asked, back = ast.literal_eval(m.group(1)), ast.literal_eval(m.group(2))
    assert asked == back
    return asked


def session(tmp_path, reverse, cart=None, steps=None, repeat=(), eye=True):
    scn = B.write_scenario(str(tmp_path / "bench.toml"), "bringup", reverse, cart)
    ee = str(tmp_path / "eeprom.bin")
    log = str(tmp_path / "bringup.log")
    sim = B.Sim(scn, ee, str(tmp_path))
    try:
        status, out, tags = B.run_bringup(sim, log, ["--steps", steps] if steps else [],
                                          repeat=repeat, eye=eye)
    finally:
        sim.stop()
    assert status == 0, out
    assert not [t for t in tags if t.endswith(".retry")], out
    return ee, open(log).read(), out, tags


@pytest.mark.parametrize("reverse", sorted(EXPECTED))
def test_bringup_finds_and_fixes_a_reversal(tmp_path, reverse):
    cart = B.write_cart(str(tmp_path / "cart.toml"), TILT_OFFSET) if reverse == "tilt_encoder" else None
    # The flywheel step (5 s of cart time to spin up) reads only the tachometer and the
    # person's eye, which none of the other three reversals touches: it runs for the
    # flywheel's own reversal and on the correct cart (below), not for the other three.
    steps = None if reverse == "flywheel_motor" else "tilt,gimbal,motor"
    # The flywheel's direction: the person here cannot tell by eye, so the gyroscope
    # check alone (tilt the cart, watch the gimbal precess) must find it.
    ee, log, out, _ = session(tmp_path, [reverse], cart, steps, eye=False)
    got = written(log)
    want = dict(EXPECTED[reverse])
    if reverse == "tilt_encoder":
        trim = got.pop("tilt_trim", None)
        expect = -TILT_OFFSET * TILT_CPR / (2 * math.pi)      # counts that make upright read 0
        assert trim is not None and abs(trim - expect) <= 1.5, (trim, expect, out)
    assert got == want, out
    assert "saved to the EEPROM" in out and "PARAM_SAVE slot" in log

    from_rest = reverse == "flywheel_motor"     # the flywheel turns as its own motor drives it
    bal = B.write_balance(str(tmp_path / "balance.toml"), [reverse], cart, from_rest=from_rest)
    status, summary = B.run_balance(bal, ee, str(tmp_path))
    assert status == 0 and summary["final_state"] == "BALANCING", summary
    blank = str(tmp_path / "blank-eeprom.bin")
    status, summary = B.run_balance(bal, blank, str(tmp_path))
    assert status != 0 and summary["final_state"] != "BALANCING", \
        "the miswired cart balanced without the fix: the test proves nothing (%s)" % summary


def test_bringup_changes_nothing_on_a_correct_cart(tmp_path):
    """... and a step asked again (`r` after it was done) runs again from its start."""
    ee, log, out, tags = session(tmp_path, [], repeat=("tilt.next", "motor.next"))
    assert tags.count("tilt.index") == 2 and tags.count("motor.pulse") == 2, tags
    assert written(log) == {}
    assert "nothing to change" in out and "PARAM_SET" not in log


def test_motor_test_on_the_firmware(tmp_path):
    """MOTOR_TEST on the real firmware: the pulse lasts what was asked and ends by itself,
    bad bounds are refused before sending (host) and by the firmware, and it is refused
    while balancing."""
    scn = B.write_scenario(str(tmp_path / "bench.toml"), "bringup")
    sim = B.Sim(scn, str(tmp_path / "eeprom.bin"), str(tmp_path))
    try:
        sim.hand("gimbal free")
        with Cart(sim.port, timeout=B.REPLY_TIMEOUT) as cart:
            cart.set({"wheel_ramp": 5000})      # RAM only: spin up at the motor's own limit
            with cart.stream(200) as s:
                list(s.samples(ticks=50))
                cart.motor_test(50, 120)
                xs = list(s.samples(ticks=600))
            driven = [x for x in xs if x.command != 0]
            assert driven and all(x.command == 50 for x in driven)
            span = driven[-1].tick - driven[0].tick
            assert 100 <= span <= 125, span            # 120 ms, sampled every 5 ticks
            assert xs[-1].command == 0 and xs[-1].tick - driven[-1].tick > 400, "not ended by itself"

            with pytest.raises(ParameterError):
                cart.motor_test(201, 100)              # the host refuses before sending
            from gyrocart.protocol import messages as msg
            reply = cart.request(msg.MsgType.MOTOR_TEST, lambda seq: msg.motor_test(seq, 500, 100))
            assert reply.status == msg.Status.E_BAD_VALUE   # and so does the firmware

            sim.hand("gimbal 0")
            cart.arm()                                 # spin up ...
            with cart.stream(50) as s:
                for x in s.samples(ticks=20000):
                    if x.state != 1:
                        break
            assert cart.status().state == 2, "flywheel did not reach READY"
            for cmd in ("tilt 3", "tilt -3", "tilt 0"):      # through the index
                sim.hand(cmd)
            assert cart.arm() == 3                     # ... and balance (the hand still holds it)
            with pytest.raises(DeviceRefused, match="BAD_STATE"):
                cart.motor_test(50, 100)
            cart.disarm()
            cart.disarm()
    finally:
        sim.stop()
