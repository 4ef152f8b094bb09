"""A plant you can swap: Runner(plant=factory) runs the unmodified firmware against
another plant model (gyrocart.hil.plantapi.PlantModel), not the shipped Plant.

The second plant here is a cart on a tilting table: the table holds the tilt where the
cart was let go, the gimbal is a motor whose speed follows its duty, the flywheel
keeps its speed.  It shares no code with gyrocart.model.plant.Plant.  The firmware,
balancing, must push the gimbal against the tilt: the opposite way for the opposite
tilt."""

import math

import numpy as np
import pytest

from gyrocart.hil import frames
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

GIMBAL_RAD_S = 1.0        # gimbal speed at full duty


class TablePlant:
    made = []             # every instance, in order (the runner makes one at boot, one at release)

    def __init__(self, cart, phi=0.0, alpha=0.0, phidot=0.0, alphadot=0.0, Omega=None, substeps=1):
        self.phi = self.tilt = float(phi)
        self.alpha = float(alpha)
        self.phidot = 0.0
        self.alphadot = float(alphadot)
        self.Omega = float(cart.Omega if Omega is None else Omega)
        self.theta = 0.0
        self.steps = []
        self._prev = (self.phi, self.alpha, self.theta, self.tilt)
        TablePlant.made.append(self)

    def step(self, dt, gimbal_duty, gimbal_brake, wheel_duty, wheel_brake, F_d=0.0):
        self.steps.append((dt, gimbal_duty, gimbal_brake))
        self._prev = (self.phi, self.alpha, self.theta, self.tilt)
        self.alphadot = 0.0 if gimbal_brake else GIMBAL_RAD_S * max(-1.0, min(1.0, gimbal_duty))
        self.alpha += self.alphadot * dt
        self.theta += self.Omega * dt
        self.phidot = 0.0          # the table holds the tilt

    def interpolate(self, s):
        now = (self.phi, self.alpha, self.theta, self.tilt)
        return tuple(a + s * (b - a) for a, b in zip(self._prev, now))

    @property
    def i_gimbal(self):
        return 0.0

    @property
    def i_wheel(self):
        return 0.0


def table_run(root, hil_elf, hil_binary, phi_deg):
    scn = load_scenario("balance", str(root))
    scn = scn.with_(duration=0.5, initial=dict(scn.initial, phi=math.radians(phi_deg), alpha=0.0))
    TablePlant.made = []
    run = Runner(scn, hil_elf, binary=hil_binary, plant=TablePlant).run()
    return run, list(TablePlant.made)


@pytest.fixture(scope="module")
def tilted(root, hil_elf, hil_binary):
    return {s: table_run(root, hil_elf, hil_binary, s * 3.0) for s in (1, -1)}


def test_the_runner_steps_the_plant_it_is_given(tilted):
    run, made = tilted[1]
    held, free = made                    # one at boot (held), one at the release
    assert len(held.steps) + len(free.steps) == run.rows_total == len(run.rows["t"])
    after = run.rows["t"] > 0
    # what was recorded is the table's state: the tilt where it was let go, held there
    assert np.all(run.rows["phi"][after] == math.radians(3.0))
    assert np.all(run.rows["phidot"][after] == 0.0)
    # the duties the plant was given are the firmware's commands (the row's bridge state
    # is the next step's input)
    duties = [d for _, d, _ in free.steps]
    assert duties[1:] == list(run.rows["gimbal_cmd"][after][:len(duties) - 1])


def test_the_firmware_balances_against_the_tilt_of_that_plant(tilted):
    means = {}
    for s, (run, _) in tilted.items():
        states = [text for _, text in run.events if text.startswith("state ")]
        assert "state BALANCING" in states, states
        balancing = run.rows["state"] == frames.STATES.index("BALANCING")
        assert balancing.sum() > 400            # most of the 0.5 s
        cmd = np.where(run.rows["gimbal_brake"], 0.0, run.rows["gimbal_cmd"])[balancing]
        means[s] = float(np.mean(cmd))
    # it drives the gimbal, the opposite way for the opposite tilt
    assert abs(means[1]) > 0.05 and abs(means[-1]) > 0.05, means
    assert np.sign(means[1]) == -np.sign(means[-1]), means
