"""The per-millisecond loop in C (hil_lib_loop, gyrocart.hil.cloop.LoopEngine) against the
runner's own steps, and the C plant against the Python one, on whole scenarios:

- with one and the same Python plant (called back from C), the loop in C gives the run
  the runner gives making every step itself, bit for bit: rows, events, telemetry,
  replies, UART bytes, the bridges' records and the encoder checks;
- the C plant in the loop in C gives the run of the C plant stepped by the runner, bit
  for bit (so --plant c over pipes is the same run too);
- the C plant and the Python plant give the same trajectory within 1e-9;
- each path is repeatable bit for bit.
The scenarios cover the hold, pushes, the flywheel's supply sagging, encoder noise, a
stall at the bridges' current limit, and a watchdog reset (faults, resets, phase lock:
where the loop stops and the runner takes over)."""

import os

import numpy as np
import pytest

from gyrocart.hil.runner import Runner, c_plant_available
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)
from repo_paths import ROOT
ANGLES = ("phi", "tilt", "alpha", "phidot", "alphadot", "omega_rpm")


@pytest.fixture(scope="module")
def c_plant(hil_binary):
    from gyrocart.hil import inproc
    if not (c_plant_available() and inproc.available(hil_binary)):
        pytest.fail("the C plant or the harness library is not built: run the tests through `make test`")


def scenario(name, noise=False):
    scn = load_scenario(os.path.join(ROOT, "hil", "scenarios", name + ".toml"), str(ROOT))
    if noise:
        scn.noise["tilt_counts"] = 0.4
        scn.noise["gimbal_counts"] = 0.3
    return scn


def run(elf, binary, name, duration, noise=False, **kw):
    r = Runner(scenario(name, noise), elf, pin=False, binary=binary, duration=duration, **kw)
    res = r.run()
    res.loop_steps = r.engine.steps if r.engine is not None else 0
    return res


def summary(res):
    return (res.events, bytes(res.uart_out), [(t, repr(m)) for t, m in res.telemetry],
            [(t, f.type, f.seq, bytes(f.payload)) for t, f in res.replies], res.resets, res.dead,
            res.late_ticks, res.bridges, res.gimbal_encoder, res.resumes, res.sim_s)


def assert_identical(a, b):
    assert set(a.rows) == set(b.rows)
    for c in a.rows:
        assert np.array_equal(a.rows[c], b.rows[c]), c
    assert summary(a) == summary(b)


# (scenario, seconds, noise): each a different reason for the loop to stop
CASES = [("balance", 1.5, True), ("push", 2.0, False), ("sag_fixed", 4.0, False),
         ("faults/wheel_stall", 1.0, False), ("faults/watchdog", 3.0, False)]


@pytest.mark.parametrize("name,duration,noise", CASES)
def test_loop_makes_the_runners_steps(protocol_elf, hil_binary, c_plant, name, duration, noise):
    ref = run(protocol_elf, hil_binary, name, duration, noise, plant="python", loop=False)
    got = run(protocol_elf, hil_binary, name, duration, noise, plant="python", loop="callbacks")
    assert ref.loop_steps == 0
    # the loop made most steps (the rest: boot, phase lock, faults, the runner's)
    assert got.loop_steps > 0.5 * len(got.rows["t"])
    assert_identical(ref, got)


@pytest.mark.parametrize("name,duration,noise", CASES[:3])
def test_c_plant_in_the_loop_as_stepped_by_the_runner(protocol_elf, hil_binary, c_plant, name, duration, noise):
    fast = run(protocol_elf, hil_binary, name, duration, noise, plant="c")
    slow = run(protocol_elf, hil_binary, name, duration, noise, plant="c", loop=False)
    assert fast.loop_steps > 0.9 * len(fast.rows["t"]) and slow.loop_steps == 0
    assert_identical(fast, slow)


@pytest.mark.parametrize("name,duration,noise", CASES)
def test_c_plant_and_python_plant_agree(protocol_elf, hil_binary, c_plant, name, duration, noise):
    c = run(protocol_elf, hil_binary, name, duration, noise, plant="c")
    py = run(protocol_elf, hil_binary, name, duration, noise, plant="python")
    assert len(c.rows["t"]) == len(py.rows["t"])
    for col in ANGLES:
        scale = max(1.0, float(np.max(np.abs(py.rows[col]))))
        assert np.max(np.abs(c.rows[col] - py.rows[col])) <= 1e-9 * scale, col
    # the same firmware run: the same encoder counts, commands and events
    for col in ("tilt_count", "gimbal_count", "fw_tilt", "fw_gimbal", "gimbal_cmd", "wheel_cmd", "state"):
        assert np.array_equal(c.rows[col], py.rows[col]), col
    assert c.events == py.events


@pytest.mark.parametrize("plant", ["c", "python"])
def test_each_path_repeatable(protocol_elf, hil_binary, c_plant, plant):
    a = run(protocol_elf, hil_binary, "push", 1.5, True, plant=plant)
    b = run(protocol_elf, hil_binary, "push", 1.5, True, plant=plant)
    assert_identical(a, b)


def test_bad_plant_name(protocol_elf):
    with pytest.raises(ValueError, match="plant"):
        Runner(scenario("balance"), protocol_elf, plant="fortran")


@pytest.mark.parametrize("keep", [None, 4, 7, 1000])
def test_recorder_columns_as_rows(keep):
    # the loop's chunks go into the recorder as columns: the same rows, ring or not
    from gyrocart.hil.recorder import COLUMNS, Recorder
    rows = [tuple(float(i * 100 + j) if j < 12 else i * 100 + j for j in range(len(COLUMNS)))
            for i in range(13)]
    one, many = Recorder(keep), Recorder(keep)
    for r in rows:
        one.add(r)
    for r in rows[:3]:
        many.add(r)
    many.add_columns([list(c) for c in zip(*rows[3:11])])
    many.add(rows[11])
    many.add_columns([list(c) for c in zip(*rows[12:])])
    a, b = one.rows(), many.rows()
    assert one.n == many.n == 13
    for c in COLUMNS:
        assert np.array_equal(a[c], b[c]), c
