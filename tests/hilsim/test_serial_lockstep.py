"""Serial traffic through the lockstep channel, at simulated times (deterministic):
gains set while balancing take effect at a tick boundary and are acknowledged; the
firmware's telemetry agrees with the plant; an unstable gain set makes the cart fall
and the supervisor cut the gimbal motor.  Needs the protocol-speaking firmware."""

import numpy as np
import pytest

from gyrocart.hil import frames, results
from gyrocart.hil.fwparams import load_table, table_path
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

T_SET = 2.0          # s: while balancing


def command(duty):
    """Signed firmware duty from the bridge's duty: OCR = d is high for d + 1 of 800 counts."""
    high = np.rint(np.abs(duty) * 800).astype(int)
    return np.where(high > 0, np.sign(duty).astype(int) * (high - 1), 0)


@pytest.fixture(scope="module")
def table(root):
    return load_table(table_path(str(root)))


@pytest.fixture(scope="module")
def balance(root, table, plant_model):
    return load_scenario("balance", str(root), table).with_(duration=3.0)


@pytest.fixture(scope="module")
def base_run(balance, protocol_elf, hil_binary):
    return Runner(balance, protocol_elf, binary=hil_binary).run()


def test_telemetry_agrees_with_the_plant_within_a_count(base_run):
    """Each telemetry frame's phi and alpha (firmware counts) against the plant's encoder
    position at the end of the exchange in which the firmware ran that tick."""
    R = base_run.rows
    assert len(base_run.telemetry) > 100
    by_tick = {int(k): i for i, k in enumerate(R["fw_tick"])}
    checked = 0
    for _, tm in base_run.telemetry:
        i = by_tick.get(tm.tick)
        if i is None or R["t"][i] < 0.05:
            continue
        # the firmware's phi is relative to the index (state 0 = upright), its alpha to power-up
        assert abs(tm.phi - R["tilt_count"][i]) <= 1, (tm, R["tilt_count"][i])
        assert abs(tm.alpha - R["gimbal_count"][i]) <= 1, (tm, R["gimbal_count"][i])
        checked += 1
    assert checked > 100


def test_gains_set_while_balancing_take_effect_at_a_tick_and_are_acknowledged(
        balance, base_run, protocol_elf, hil_binary, table):
    """M_2 (a constant added to the gimbal command) raised by 100 duty steps at T_SET.
    The run is deterministic, so up to the tick the new value applies it is bit for bit
    the run without the change; at that tick the bridge's duty jumps by exactly 100."""
    step = 100
    serial = [{"t": T_SET, "send": "params", "params": {"m2": step}}]
    run = Runner(balance.with_(serial=serial), protocol_elf, binary=hil_binary).run()
    a, b = command(base_run.rows["gimbal_cmd"]), command(run.rows["gimbal_cmd"])
    t = run.rows["t"]
    diff = np.nonzero(a != b)[0]
    assert len(diff), "the new M_2 never changed the command"
    k = diff[0]
    assert t[k] >= T_SET
    # the change: exactly `step` duty steps (unless the command saturated)
    assert b[k] - a[k] == step
    # acknowledged: a PARAM_SET reply, status OK, carrying the value now in force
    acks = [(tt, fr) for tt, fr in run.replies if fr.type == frames.PARAM_SET | 0x80]
    assert acks, "no PARAM_SET reply"
    t_ack, fr = acks[-1]
    assert fr.payload[0] == 0 and fr.payload[2] == table["m2"].id
    assert int.from_bytes(fr.payload[3:5], "little", signed=True) == step
    # the value was applied at a tick start before the reply; its first command goes
    # out at the next commit: within two ticks of the reply
    assert abs(t[k] - t_ack) <= 2.5e-3


def test_unstable_gains_over_serial_fall_and_the_gimbal_is_cut(balance, protocol_elf, hil_binary, table):
    serial = [{"t": T_SET, "send": "params", "params": {"k_alpha": 256}}]
    crit = dict(balance.criteria, final_state="fallen", settle_within_s=-1.0, max_phi_deg=1e9,
                gimbal_safe_after_s=0.01)
    scn = balance.with_(serial=serial, criteria=crit, duration=5.0)
    run = Runner(scn, protocol_elf, binary=hil_binary).run()
    lim = results.phi_limit_rad(scn, table, scn.make_cart())
    summary = results.summarize(run, lim)
    out = results.check_criteria(run, summary, lim)
    failed = ["%s: %s" % (n, d) for n, ok, d in out if not ok]
    assert not failed, "; ".join(failed)
    assert summary["fall_time_s"] > T_SET
