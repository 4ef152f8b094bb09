"""Serial traffic through the lockstep channel, at simulated times (deterministic):
gains set while balancing take effect at a tick boundary and are acknowledged; the
firmware's telemetry agrees with the plant; an unstable gain set makes the cart fall
and the supervisor cut the gimbal motor.  Needs the protocol-speaking firmware."""

import numpy as np
import pytest

from gyrocart.hil import frames, results
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

T_SET = 2.0          # s: while balancing


def command(duty):
    """Signed firmware duty from the bridge's duty: OCR = d is high for d + 1 of 800 counts."""
    high = np.rint(np.abs(duty) * 800).astype(int)
    return np.where(high > 0, np.sign(duty).astype(int) * (high - 1), 0)


@pytest.fixture(scope="module")
def table(protocol_elf):
    return load_table(protocol_elf)


@pytest.fixture(scope="module")
def balance(root, table):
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
    the run without the change; at that tick the bridge's duty jumps by exactly 100.
    A reversal passes through one disconnected tick (firmware/drv/motors.c: DIRECTION
    never changes under a running PWM), so the step goes the way the command points."""
    a = command(base_run.rows["gimbal_cmd"])
    at = a[np.searchsorted(base_run.rows["t"], T_SET)]
    step = 100 if at >= 0 else -100
    serial = [{"t": T_SET, "send": "params", "params": {"m2": step}}]
    run = Runner(balance.with_(serial=serial), protocol_elf, binary=hil_binary).run()
    b = command(run.rows["gimbal_cmd"])
    t = run.rows["t"]
    diff = np.nonzero(a != b)[0]
    assert len(diff), "the new M_2 never changed the command"
    k = diff[0]
    assert t[k] >= T_SET
    # a change of sign goes through one tick with the PWM disconnected first (the bridge's
    # DIRECTION never changes under a running PWM: firmware/drv/motors.h)
    if a[k] * (a[k] + step) < 0:
        assert b[k] == 0
        k += 1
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
    # K_alpha > 0 (the paper's unstable case), a gain: live, set while balancing; the
    # gimbal limit out of the way (as in hil/scenarios/unstable.toml) so that it is the
    # fall the supervisor must catch - a limit, of class idle: set before the arming.
    # k_alpha +529 mirrors the default -529 (unstable pole +1.5 /s; with the 0.2 N m dither
    # the gearhead does not stick and it falls about 3 s after the set: an 8 s run).  The
    # dither pinned: this checks the law's own fall (with the observer it falls too, within
    # 3.5 s of the set; the observer's model feeds the rates back: docs/friction.md)
    serial = [{"t": T_SET, "send": "params", "params": {"k_alpha": 529}}]
    crit = dict(balance.criteria, final_state="fallen", settle_within_s=-1.0, max_phi_deg=1e9,
                gimbal_safe_after_s=0.01, rest_after_s=-1.0)
    fw = dict(balance.firmware, params=dict(balance.firmware["params"], alpha_limit=30000, obs_hz=0,
                                            dither=2492, dither_ticks=10))
    scn = balance.with_(serial=serial, criteria=crit, duration=8.0, firmware=fw)
    run = Runner(scn, protocol_elf, binary=hil_binary).run()
    lim = results.phi_limit_rad(scn, table, scn.make_cart())
    summary = results.summarize(run, lim)
    out = results.check_criteria(run, summary, lim)
    failed = ["%s: %s" % (n, d) for n, ok, d in out if not ok]
    assert not failed, "; ".join(failed)
    assert summary["fall_time_s"] > T_SET


def test_eeprom_persists_between_runs(balance, protocol_elf, hil_binary, table, tmp_path):
    """A value saved to the EEPROM in one run is there in the next, through the image file."""
    ee = tmp_path / "sim.eeprom"
    short = balance.with_(duration=0.3, criteria=dict(balance.criteria, final_state="any"))
    # (auto_rearm: a parameter the firmware takes while balancing, class live)
    first = short.with_(serial=[{"t": 0.05, "send": "params", "params": {"auto_rearm": 2}},
                                {"t": 0.06, "send": "save", "params": {}}])
    run1 = Runner(first, protocol_elf, binary=hil_binary, eeprom=str(ee)).run()
    saves = [fr for _, fr in run1.replies if fr.type == frames.PARAM_SAVE | 0x80]
    assert saves and saves[0].payload[0] == 0, saves
    assert ee.stat().st_size == 4096
    # the next run sets nothing; it asks what is in force after boot
    second = short.with_(firmware=dict(short.firmware, params={}),
                         serial=[{"t": 0.05, "send": "get", "params": {"auto_rearm": 0}}])
    run2 = Runner(second, protocol_elf, binary=hil_binary, eeprom=str(ee)).run()
    gets = [fr for _, fr in run2.replies if fr.type == frames.PARAM_GET | 0x80]
    assert gets and gets[0].payload[0] == 0
    assert gets[0].payload[2] == table["auto_rearm"].id
    assert int.from_bytes(gets[0].payload[3:5], "little") == 2
    # and without the image file the firmware starts from its defaults
    run3 = Runner(second, protocol_elf, binary=hil_binary).run()
    gets = [fr for _, fr in run3.replies if fr.type == frames.PARAM_GET | 0x80]
    assert int.from_bytes(gets[0].payload[3:5], "little") == table["auto_rearm"].default


def test_injected_thermal_flag_faults_and_cuts_the_gimbal(balance, protocol_elf, hil_binary):
    """The gimbal bridge's THERMAL FLAG pulled low at 1 s while balancing: the supervisor
    latches its thermal fault (SUP_F_THERMAL_GIMBAL) and the gimbal bridge stops driving."""
    scn = balance.with_(duration=1.5, faults=[{"t": 1.0, "duration": 0.0, "kind": "thermal_gimbal",
                                              "counts": 0.0}])
    run = Runner(scn, protocol_elf, binary=hil_binary).run()
    tel = [tm for t, tm in run.telemetry if t >= 0.5]
    assert tel[0].state == frames.STATES.index("BALANCING")
    assert tel[-1].state == frames.STATES.index("FAULT") and tel[-1].faults & 0x0004
    R = run.rows
    after = R["t"] >= 1.01
    assert not np.any((R["gimbal_cmd"][after] != 0) & ~R["gimbal_brake"][after])


def test_watchdog_reset_relocks_the_phase_and_the_cart_recovers(balance, protocol_elf, hil_binary):
    """The tick's timer stopped at 1 s (a poke of TCCR0 = 0): the watchdog resets the MCU,
    the runner finds the new tick phase, and every exchange after holds one tick again;
    the firmware re-arms itself (auto_rearm, recovery.h) and keeps the cart up."""
    scn = balance.with_(duration=2.5, faults=[{"t": 1.0, "duration": 0.0, "kind": "stop_tick",
                                              "counts": 0.0}])
    run = Runner(scn, protocol_elf, binary=hil_binary).run()
    ev = [e for _, e in run.events]
    assert run.resets == 1 and "MCU reset" in ev and "phase locked again" in ev
    t_lock = [t for t, e in run.events if e == "phase locked again"][0]
    R = run.rows
    after = R["t"] > t_lock + 0.002
    assert np.all(np.diff(R["fw_tick"][after]) == 1)
    tel = [tm for t, tm in run.telemetry if t > t_lock]
    assert tel and tel[-1].state == frames.STATES.index("BALANCING")
    assert np.max(np.abs(R["phi"][after])) < np.radians(6)


def test_step_boundaries_sit_just_after_the_motor_commit(balance, protocol_elf, hil_binary):
    """With the harness sampling the PWM every 100 cycles: whenever the gimbal duty changed
    in a step, the new value was there only in the step's last few samples - the firmware
    committed it shortly before the boundary, so the plant, which takes the end-of-step
    value for the whole next step, is late by only those cycles (not by up to a tick)."""
    outs = []
    run = Runner(balance.with_(duration=1.5), protocol_elf, binary=hil_binary,
                 harness_extra=["--duty-sample", "100"],
                 reply_hook=lambda n, out: outs.append((n, out))).run()
    assert run.phase_locked
    late = []
    for (_, a), (n, b) in zip(outs, outs[1:]):
        if n == 16000 and b.gimbal_high != a.gimbal_high and b.n_duty_samples == 160:
            new = (b.gimbal_high_sum - 160 * a.gimbal_high) / (b.gimbal_high - a.gimbal_high)
            late.append(new * 100)          # cycles the new duty was on before the boundary
    assert len(late) > 500
    assert max(late) <= 700, max(late)      # measured: 400-500 cycles (25-31 us)
