"""Arming a flywheel that coasts through wheel_arm, as `gyrocart sim --pty` sessions do.

In a --pty session the plant's flywheel starts at speed while the firmware boots into
INIT, so the wheel coasts (about 120 rpm/s) until the person at the tool sends the
first ARM.  When that ARM came as the coasting wheel passed just above wheel_arm
(about 8.3 s into a session: the end-to-end tests' timing under load), the firmware
went READY at once, `gyrocart arm` sent the second ARM within a few ms, and the cart
fell: the speed loop took the wheel over at duty 0 and braked it below wheel_arm,
which faults WHEEL_SLOW while balancing.  Reproduced here deterministically: the
--pty semantics (held until the firmware drives the gimbal, default parameters) with
the two ARMs as lockstep bytes at simulated times, for several speeds at the ARM.
"""

import numpy as np
import pytest

from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

WHEEL_ARM = 4000             # rpm, the firmware's default (param_table.h)
SECOND_ARM_S = 0.004         # s after the first: as `gyrocart arm` does once it sees READY


@pytest.mark.parametrize("rpm_at_arm", [4005, 4015, 4030, 4050])
def test_arm_right_after_ready_on_a_coasting_wheel_balances(rpm_at_arm, root, protocol_elf,
                                                             hil_binary):
    table = load_table(protocol_elf)
    base = load_scenario("balance", str(root), table)
    t_spin = 0.2             # the first speed measurement (a 64-tick window) is valid by then
    # the plant's wheel coasts down from flywheel_rpm at ~120 rpm/s until t_spin
    start_rpm = rpm_at_arm + 120.0 * t_spin
    scn = base.with_(
        initial=dict(base.initial, flywheel="at_speed", flywheel_rpm=start_rpm),
        firmware=dict(base.firmware, spin=False, arm=False, params={}),   # a --pty session
        serial=[{"t": t_spin, "send": "arm", "params": {}},
                {"t": t_spin + SECOND_ARM_S, "send": "arm", "params": {}}])
    run = Runner(scn, protocol_elf, binary=hil_binary, duration=t_spin + 1.5,
                 release_on_drive=True).run()
    states = [e for _, e in run.events if e.startswith("state ")]
    R = run.rows
    at_arm = R["omega_rpm"][np.searchsorted(R["t"], t_spin)]
    assert abs(at_arm - rpm_at_arm) < 15, at_arm            # the case meant
    assert "state BALANCING" in states, run.events          # the second ARM was taken
    assert states[-1] == "state BALANCING", run.events      # and no WHEEL_SLOW fault after it
    # the release transient of the default gains (LQR with alpha at most 10 deg, which
    # lets phi swing further than alpha) at ~4000 rpm: 6.6-6.8 deg, well inside phi_limit (15)
    assert np.degrees(np.abs(R["phi"])).max() < 8.0
