"""The lockstep itself, on whatever firmware is built (it need not balance):
determinism, pausing, the firmware counting exactly what the plant did, noise seeds."""

import os
import signal
import time

import numpy as np
import pytest

from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

DURATION = 1.0      # s after release (plus the 0.2 s hold): about 0.2 s of CPU per run


@pytest.fixture(scope="module")
def scn(root, plant_model):
    return load_scenario("balance", str(root)).with_(duration=DURATION)


def run(scn, elf, binary, **kw):
    return Runner(scn, elf, binary=binary, **kw).run()


@pytest.fixture(scope="module")
def baseline(scn, hil_elf, hil_binary):
    return run(scn, hil_elf, hil_binary)


def same(a, b):
    assert a.rows.keys() == b.rows.keys()
    for k in a.rows:
        assert a.rows[k].dtype == b.rows[k].dtype
        assert a.rows[k].tobytes() == b.rows[k].tobytes(), k
    assert a.uart_out == b.uart_out
    assert a.events == b.events


def test_phase_locked_to_the_control_tick(baseline):
    """Exactly one control tick's sensor snapshot in every exchange (fw_tick is the
    firmware's own tick_in.tick), and the firmware saw no late tick (its interval_max)."""
    assert baseline.phase_locked
    ticks = baseline.rows["fw_tick"]
    assert np.all(np.diff(ticks) == 1)
    assert baseline.late_ticks == 0


def test_same_scenario_same_trajectory_bit_for_bit(scn, baseline, hil_elf, hil_binary):
    same(baseline, run(scn, hil_elf, hil_binary))


def test_pausing_either_side_changes_nothing(scn, baseline, hil_elf, hil_binary):
    """The harness as its own process (over pipes), stopped twice; the plant paused once.
    The baseline ran the harness in-process where it is built: the two ways agree too."""
    def pause(i, h):
        if i in (50, 600):
            os.kill(h.proc.pid, signal.SIGSTOP)       # the harness stops ...
            time.sleep(0.05)                           # ... and so does the plant
            os.kill(h.proc.pid, signal.SIGCONT)
        elif i == 300:
            time.sleep(0.05)
    same(baseline, run(scn, hil_elf, hil_binary, pause_hook=pause, inprocess=False))


def test_pinning_changes_nothing(scn, baseline, hil_elf, hil_binary):
    same(baseline, run(scn, hil_elf, hil_binary, pin=False, inprocess=False))


def test_in_process_and_over_pipes_the_same_run(scn, baseline, hil_elf, hil_binary):
    from gyrocart.hil import inproc
    if not inproc.available(hil_binary):
        pytest.skip("the in-process harness (hil/build/libgyrocart-hil.so) is not built")
    assert baseline.inprocess                          # the default where it is built
    piped = run(scn, hil_elf, hil_binary, inprocess=False)
    assert not piped.inprocess
    same(baseline, piped)
    paused = run(scn, hil_elf, hil_binary, inprocess=True,
                 pause_hook=lambda i, h: time.sleep(0.05) if i in (50, 600) else None)
    same(baseline, paused)


def test_the_firmware_counts_what_the_plant_did(baseline):
    """The firmware's own decoder state (enc_tilt, enc_gimbal in its RAM) against the plant's
    encoder position at the end of every step: equal but for an edge in the last cycles."""
    R = baseline.rows
    # the firmware counts from its power-up state: take the first step's difference as zero
    d_tilt = (R["fw_tilt"] - R["tilt_count"]) - (R["fw_tilt"][0] - R["tilt_count"][0])
    d_gim = (R["fw_gimbal"] - R["gimbal_count"]) - (R["fw_gimbal"][0] - R["gimbal_count"][0])
    for d, count in ((d_tilt, R["tilt_count"]), (d_gim, R["gimbal_count"])):
        # a difference is only ever the firmware one count behind, in the direction of
        # motion: an edge the harness applied in the step's last cycles whose interrupt
        # had not run yet
        motion = np.sign(np.diff(count, prepend=count[0]))
        lag = d != 0
        assert np.all(d[lag] == -motion[lag]), d[lag]
        assert np.mean(lag) < 0.05
    # and the encoders did move: tens of tilt counts, hundreds of gimbal counts
    assert np.ptp(R["tilt_count"]) > 20 and np.ptp(R["gimbal_count"]) > 200


def test_noise_seed_reproduces_and_differs(scn, hil_elf, hil_binary):
    noisy = scn.with_(noise={"tilt_counts": 0.4, "gimbal_counts": 0.4}, duration=0.3)
    a = run(noisy, hil_elf, hil_binary)
    b = run(noisy, hil_elf, hil_binary)
    c = run(noisy.with_(seed=noisy.seed + 1), hil_elf, hil_binary)
    same(a, b)
    assert a.rows["fw_tilt"].tobytes() != c.rows["fw_tilt"].tobytes()


def test_encoder_jump_fault_is_what_the_firmware_counts(scn, hil_elf, hil_binary):
    """A tilt encoder that loses 40 counts at once at 0.5 s: the encoder's output is 40
    counts off the true tilt from then on, and the firmware counts exactly that output."""
    from gyrocart.hil.coupling import Encoders
    f = [{"t": 0.5, "duration": 0.0, "kind": "tilt_encoder_jump", "counts": -40.0}]
    faulty = scn.with_(faults=f, duration=0.8)
    a = run(faulty, hil_elf, hil_binary)
    same(a, run(faulty, hil_elf, hil_binary))
    assert "fault tilt_encoder_jump -40 counts" in [e for _, e in a.events]
    R = a.rows
    k = Encoders(scn.make_cart()).k_tilt
    # the encoder's output against the true (sensor-filtered) tilt, both at each step's end
    off = R["tilt_count"] - np.floor(R["tilt"] * k)
    assert np.all(off[R["t"] < 0.499] == 0) and np.all(off[R["t"] > 0.501] == -40)
    fw = (R["fw_tilt"] - R["tilt_count"]) - (R["fw_tilt"][0] - R["tilt_count"][0])
    assert np.all(np.abs(fw[R["t"] > 0.52]) <= 1)         # the firmware follows the output
