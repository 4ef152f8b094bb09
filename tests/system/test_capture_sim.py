"""The firmware's capture (docs/protocol.md, "Capture") on the simulated cart, checked
against the HIL's own record of the same ticks.

- During a MOTOR_TEST pulse (cart held, flywheel stopped), through the host API
  (gyrocart.device.capture.capture) against `gyrocart sim --pty --csv`: the captured
  gimbal duty of every tick is the duty the HIL's bridge saw in the tick after it (the
  firmware commits a tick's outputs at the next tick's start), the pulse lasts exactly
  its ticks; alpha is the HIL's gimbal count of the step holding that tick's snapshot,
  or one of the counts the encoder passed through in that step (the snapshot comes
  before the step's end); phi is the tilt count exactly; the flywheel stays still.
- While balancing (a batch run, deterministic): the run is the same, row for row, as
  the run without a capture through the capture's start and recording (the read-back
  after it is link traffic like any other request's); both duties are exact against the HIL's
  record, phi and alpha against the counts of the step holding the tick's snapshot (an edge
  in that step may come after the snapshot), and phi, alpha, wheel_rpm equal the telemetry
  frames the firmware sent for the same ticks.
- The flywheel experiment with the existing modes: SPINUP with the ramp and the speed
  loop's gain at their maxima drives the wheel at exactly wheel_duty from the second
  speed-loop period on; DISARM then lets it coast (duty 0, speed falling).
- Refusals: the host's one-line errors before sending, the firmware's E_BAD_VALUE /
  E_BUSY / E_RANGE for requests the host would not send, and an error (Ctrl-C) while
  recording leaves no capture running.
"""

import csv
import os

import numpy as np
import pytest

import bringup_bench as B
import capture_bench as CB
from gyrocart.device import Cart
from gyrocart.device.capture import capture
from gyrocart.device.errors import DeviceRefused, ParameterError
from gyrocart.protocol import messages as msg

HIL = os.path.join(B.ROOT, "hil", "build", "gyrocart-hil")


@pytest.fixture(autouse=True)
def built():
    missing = [p for p in (CB.ELF, HIL) if not os.path.exists(p)]
    if missing:
        pytest.fail("%s missing: run the tests through `make test`" % ", ".join(missing))


class Sim(B.Sim):
    """bringup_bench.Sim with the run's rows streamed to a CSV file (--csv)."""

    def __init__(self, scenario, eeprom, cwd, csv_path):
        super().__init__(scenario, eeprom, cwd, ["--csv", csv_path])


def read_rows(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [h.split("[")[0] for h in rows[0]]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return {n: data[:, k] for k, n in enumerate(names)}


def test_capture_during_a_motor_test_is_the_hils_record(tmp_path):
    scn = B.write_scenario(str(tmp_path / "bench.toml"), "bringup")
    rows = str(tmp_path / "run.csv")
    sim = Sim(scn, str(tmp_path / "eeprom.bin"), str(tmp_path), rows)
    try:
        sim.hand("gimbal free")
        with Cart(sim.port, timeout=B.REPLY_TIMEOUT) as cart:
            got = capture(cart, ["phi", "alpha", "gimbal_duty", "wheel_duty", "wheel_count"], 180,
                          during=lambda: cart.motor_test(-120, 100))
            assert cart.status().state == 0          # INIT throughout: flywheel stopped
    finally:
        sim.stop()
    R = read_rows(rows)
    at = {int(t): i for i, t in enumerate(R["fw_tick"]) if t >= 0}
    n = len(got["tick"])
    assert n == 180 and list(got["tick"]) == list(range(got["first_tick"], got["first_tick"] + 180))
    assert got["period"] == 0.001 and got["t"][-1] == pytest.approx(0.179)
    i = np.array([at[t] for t in got["tick"]])
    duty = got["gimbal_duty"]
    # the pulse: exactly its 100 ticks at the asked duty (gmotor_sign 1), braked around it
    assert np.count_nonzero(duty) == 100 and set(duty[duty != 0]) == {-120}
    assert duty[0] == 0 and duty[-1] == 0
    on = np.flatnonzero(duty)
    assert on[-1] - on[0] == 99
    # the duty of tick k is what the HIL's bridge held during the next tick's step
    assert [CB.bridge_duty(R, j + 1) for j in i] == list(duty)
    # phi: the cart is held, its count exact; the flywheel does not move
    assert list(got["phi"]) == list(R["tilt_count"][i].astype(int))
    assert set(got["wheel_duty"]) == {0} and len(set(got["wheel_count"])) == 1
    # alpha: the plant's count at the snapshot, between the counts at the start and at
    # the end of the step that holds it (the gimbal turns one way during the pulse)
    g = R["gimbal_count"].astype(int)
    a = got["alpha"]
    lo, hi = np.minimum(g[i - 1], g[i]), np.maximum(g[i - 1], g[i])
    assert np.all((lo <= a) & (a <= hi)), [(k, a[k], g[i[k] - 1], g[i[k]]) for k in np.flatnonzero((a < lo) | (a > hi))]
    assert np.count_nonzero(a == g[i]) >= 0.75 * n      # and mostly the step's end count
    assert a[0] == 0 and a[-1] < -1000                  # it moved, and only after the pulse began
    assert np.all(a[:on[0] + 1] == 0)


def test_capture_refusals_and_an_interrupted_capture(tmp_path):
    scn = B.write_scenario(str(tmp_path / "bench.toml"), "bringup")
    sim = B.Sim(scn, str(tmp_path / "eeprom.bin"), str(tmp_path))
    try:
        with Cart(sim.port, timeout=B.REPLY_TIMEOUT) as cart:
            cap = cart.capture_status().capacity
            with pytest.raises(ParameterError, match="no channel 'beta'"):
                capture(cart, ["alpha", "beta"], 100)
            with pytest.raises(ParameterError, match="buffer holds %d" % cap):
                capture(cart, list(msg.CAPTURE_CHANNELS), cap)
            with pytest.raises(ParameterError, match="decimate must be 1..255"):
                capture(cart, ["alpha"], 100, decimate=0)
            assert cart.capture_status().state == msg.CAPTURE_IDLE    # nothing was sent

            # what the host does not send, the firmware refuses itself
            def raw(mask, decimate, records):
                return cart.request(msg.MsgType.CAPTURE, lambda s: msg.capture(s, mask, decimate, records))
            assert raw(0x03, 1, cap // 2 + 1).status == msg.Status.E_BAD_VALUE
            assert raw(0x03, 0, 10).status == msg.Status.E_BAD_VALUE
            assert raw(0x01, 1, 0).status == msg.Status.E_BAD_VALUE
            assert cart.capture_status().state == msg.CAPTURE_IDLE
            r = cart.request(msg.MsgType.CAPTURE_READ, lambda s: msg.capture_read(s, 0))
            assert r.status == msg.Status.E_RANGE and r.values == []     # nothing taken yet

            st = cart.capture_start(0x01, 255, min(1000, cap))        # ~255 s: still running
            assert st.state == msg.CAPTURE_RUNNING
            with pytest.raises(DeviceRefused, match="already recording"):
                cart.capture_start(0x01, 1, 10)
            r = cart.request(msg.MsgType.CAPTURE_READ, lambda s: msg.capture_read(s, 0))
            assert r.status == msg.Status.E_BUSY and r.values == []
            st = cart.capture_stop()
            assert st.state == msg.CAPTURE_DONE and st.mask == 0x01 and st.count >= 1

            # an interrupted experiment (Ctrl-C in `during`) leaves no capture running
            def interrupted():
                raise KeyboardInterrupt
            with pytest.raises(KeyboardInterrupt):
                capture(cart, ["alpha"], 900, during=interrupted)
            st = cart.capture_status()
            assert st.state == msg.CAPTURE_DONE and st.count < 900
    finally:
        sim.stop()


BALANCE_MASK = 0b01101111      # phi, alpha, gimbal_duty, wheel_duty, wheel_rpm, u


def test_capture_while_balancing_is_exact_and_changes_nothing():
    scn = CB.scenario("balance", duration=1.2)
    base, _ = CB.run(scn, [], duration=1.2)
    res, cap = CB.run(scn, [], capture_at=0.5, mask=BALANCE_MASK, decimate=1, records=160, duration=1.2)
    assert cap["start"].status == msg.Status.OK and cap["start"].state == msg.CAPTURE_RUNNING
    st = cap["status"]
    assert st.state == msg.CAPTURE_DONE and st.count == 160
    rec = CB.records(cap, BALANCE_MASK)
    assert len(rec["phi"]) == 160
    # the capture changes nothing the cart does: the same run, row for row, through the
    # start and every recording tick, up to the read-back (after it, as after any
    # requests, the UART's interrupts have preempted ticks at other instants)
    t_read = min(t for t, r in cap["replies"] if r is cap["status"])
    same = res.rows["t"] < t_read - 0.01
    assert res.rows["t"][same][-1] > 0.5 + 0.16
    for c in ("phi", "alpha", "gimbal_cmd", "gimbal_brake", "wheel_cmd", "omega_rpm", "state"):
        assert np.array_equal(base.rows[c][same], res.rows[c][same]), c
    R, at = CB.rows_by_tick(res)
    ticks = st.first_tick + np.arange(160)
    i = np.array([at[int(t)] for t in ticks])
    assert set(R["state"][i]) == {3}                                  # BALANCING throughout
    # phi: the HIL's tilt count of the step holding the tick's snapshot - or, in a step in
    # which the tilt encoder passed a count, the count before it: the snapshot comes before
    # the step's end, as for alpha below (measured with the observer, the default: one such
    # record of 160, the count going -34 -> -33 in that step after the snapshot; the run is
    # the same with and without the capture, so it is the timing of the edge, not the capture)
    tc = R["tilt_count"].astype(int)
    assert all(p == tc[j] or (tc[j - 1] != tc[j] and p == tc[j - 1]) for p, j in zip(rec["phi"], i))
    assert sum(p == tc[j] for p, j in zip(rec["phi"], i)) >= 150
    assert [CB.bridge_duty(R, j + 1) for j in i] == list(rec["gimbal_duty"])
    assert [CB.bridge_duty(R, j + 1, "wheel") for j in i] == list(rec["wheel_duty"])
    assert len(set(rec["gimbal_duty"])) > 20 and np.count_nonzero(rec["wheel_duty"]) > 0
    g = R["gimbal_count"].astype(int)
    a = rec["alpha"]
    assert np.all((np.minimum(g[i - 1], g[i]) - 1 <= a) & (a <= np.maximum(g[i - 1], g[i]) + 1))
    # the same ticks in the firmware's own telemetry
    tel = {m.tick: m for _, m in res.telemetry}
    both = [k for k, t in enumerate(ticks) if int(t) in tel]
    assert len(both) >= 15
    for k in both:
        m = tel[int(ticks[k])]
        assert (m.phi, m.alpha, m.wheel_rpm) == (rec["phi"][k], rec["alpha"][k], rec["wheel_rpm"][k])


def test_fixed_duty_spin_up_and_coast_down():
    """SPINUP gives a spin-up at a fixed duty (docs/protocol.md, "Capture"): with
    wheel_ramp and wheel_kp at their maxima the speed loop's duty is wheel_duty from its
    second period (16 ticks) on, until the speed nears wheel_rpm; DISARM then coasts."""
    duty = 500
    base = CB.scenario("bringup")
    scn = base.with_(initial=dict(base.initial, hold_s=5.0), duration=0.05, firmware=dict(
        base.firmware, params=dict(base.firmware["params"], wheel_ramp=10000, wheel_kp=32767,
                                   wheel_duty=duty)))
    mask = 0b00011000          # wheel_duty, wheel_count
    spin = [(-4.9, msg.MsgType.ARM, b"")]
    res, up = CB.run(scn, spin, capture_at=-4.9, mask=mask, decimate=4, records=450, duration=0.05)
    rec = CB.records(up, mask)
    assert len(rec["wheel_duty"]) == 450
    first = up["status"].first_tick
    k32 = 32 // 4 + 1
    assert set(rec["wheel_duty"][k32:]) == {duty}, np.unique(rec["wheel_duty"], return_counts=True)
    assert set(rec["wheel_duty"][:k32]) <= {0, duty}
    R, at = CB.rows_by_tick(res)
    i = np.array([at[first + 4 * k] for k in range(450)])
    assert [CB.bridge_duty(R, j + 1, "wheel") for j in i] == list(rec["wheel_duty"])
    speed = np.diff(rec["wheel_count"].astype(np.int64))
    assert speed[-1] > speed[40] > 0                     # accelerating all along
    # then the coast-down: DISARM (SPINUP/READY -> INIT), the wheel's duty 0
    res2, down = CB.run(scn, spin + [(-2.5, msg.MsgType.DISARM, b"")], capture_at=-2.4, mask=mask,
                        decimate=8, records=250, duration=0.05)
    rec2 = CB.records(down, mask)
    assert set(rec2["wheel_duty"]) == {0}
    s2 = np.diff(rec2["wheel_count"].astype(np.int64))
    assert s2[0] > s2[-1] > 0                            # slowing, still turning
