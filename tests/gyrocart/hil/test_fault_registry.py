"""Fault injectors are registered by kind (gyrocart.hil.faults.INJECTORS): the scenario
loader accepts exactly the registered kinds, and the runner applies a kind's injector
in the steps its window covers - also for a kind registered outside the package."""

import pytest

from gyrocart.errors import InputFileError
from gyrocart.hil import faults
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

SCENARIO = '''
name = "registry"
duration = 0.3
[initial]
phi_deg = 0.5
alpha_deg = 0.0
flywheel = "at_speed"
hold_s = 0.2
[firmware]
params = { gimbal_cpr = 2000, gimbal_gear = 1510, alpha_limit = 3000 }
[[fault]]
t = 0.1
duration = 0.05
kind = "%s"
'''


def scenario(tmp_path, root, kind):
    p = tmp_path / "registry.toml"
    p.write_text(SCENARIO % kind)
    return load_scenario(str(p), str(root))


def test_an_unknown_kind_is_refused_with_the_registered_ones(tmp_path, root, plant_model):
    with pytest.raises(InputFileError) as e:
        scenario(tmp_path, root, "thermal_gimbol")
    msg = str(e.value)
    assert "\n" not in msg and "fault[0].kind" in msg and "'thermal_gimbol'" in msg
    for kind in faults.INJECTORS:
        assert repr(kind) in msg


def test_a_registered_kind_is_loaded_and_applied_in_its_window(tmp_path, root, hil_elf, hil_binary):
    seen = []

    @faults.injector("test_recorder")
    class Recorder(faults.Injector):
        def apply(self, tm, sf):
            seen.append(tm)
            sf.levels &= ~faults.H.LVL_GIMBAL_THERMAL     # the gimbal bridge's flag low

    try:
        scn = scenario(tmp_path, root, "test_recorder")
        run = Runner(scn, hil_elf, binary=hil_binary).run()
    finally:
        del faults.INJECTORS["test_recorder"]
    # the step middles in [0.1, 0.15): 50 steps of 1 ms
    assert len(seen) == 50 and 0.1 <= min(seen) and max(seen) < 0.15, seen
    # and the firmware saw the flag low: it leaves BALANCING for FAULT inside the window
    states = [(t, text) for t, text in run.events if text.startswith("state ")]
    assert states[-2][1] == "state BALANCING" and states[-1][1] == "state FAULT", states
    assert 0.1 < states[-1][0] < 0.15, states
    with pytest.raises(InputFileError):
        scenario(tmp_path, root, "test_recorder")   # unregistered again
