"""The cart comes to rest against its gimbal gearhead's friction (HIL, the firmware ELF).

The default balance (the disturbance observer at 160 Hz, the firmware's default
compensation), the same on a plant with a sharp friction law (omega_c = 0.03 rad/s) and with
twice the Coulomb friction, and each of the three with the 0.2 N m dither alone instead (the
observer off; balance_dither.toml is the first), must hold |phi| < 0.1 deg and |alpha| < 1
deg from 3 s on, the observer at a fraction of the dither's RMS duty; with the compensation
off the same cart cycles (stick-slip), so the rest check is seen to fail there; and the
compensation is live-tunable: the dither or the observer switched on by PARAM_SET while
BALANCING, it is accepted and stops the cycle.
"""

import pytest

from gyrocart.hil import frames, results
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

REST = {"rest_after_s": 3.0, "rest_phi_deg": 0.1, "rest_alpha_deg": 1.0}


def _run(scn, elf, binary, table):
    run = Runner(scn, elf, binary=binary).run()
    lim = results.phi_limit_rad(scn, table, scn.make_cart())
    summary = results.summarize(run, lim)
    return run, summary, results.check_criteria(run, summary, lim)


def _with_dither(scn, table):
    from gyrocart.hil.gains import compensation_to_raw
    from gyrocart.model.cart import load_cart
    from gyrocart.model.compensation import Compensation
    conv = compensation_to_raw(load_cart(scn.cart_path), Compensation(dither=0.2, dither_ticks=10), table)
    return scn.with_(firmware=dict(scn.firmware, params=dict(scn.firmware["params"], **conv)))


@pytest.mark.parametrize("which", ["observer", "dither"])
@pytest.mark.parametrize("name,override", [
    ("balance", {}),
    ("balance_sharp", {"gimbal_motor": {"omega_c": 0.03}}),
    ("balance_friction2x", {"gimbal_motor": {"tau_c": 7.0e-3}}),
])
def test_comes_to_rest(name, override, which, protocol_elf, hil_binary, root):
    table = load_table(protocol_elf)
    scn = load_scenario(name, str(root), table)
    # the scenario asks for rest with the limits, on the plant it says
    assert {k: scn.criteria[k] for k in REST} == REST
    assert scn.cart_override == override
    if override:
        motor = scn.make_cart().gimbal_motor
        assert all(getattr(motor, k) == v for k, v in override["gimbal_motor"].items())
    if which == "dither":
        scn = _with_dither(scn, table)
    p = scn.firmware["params"]
    assert (p["obs_hz"], p["dither"]) == ((160, 0) if which == "observer" else (0, 2492))
    run, s, crit = _run(scn, protocol_elf, hil_binary, table)
    rest = s["rest"]
    assert s["final_state"] == "BALANCING"
    assert rest["max_abs_phi_deg"] < 0.1 and rest["max_abs_alpha_deg"] < 1.0, rest
    assert [ok for n, ok, _ in crit if n == "rest"] == [True]
    # what holding it costs: the dither's square wave about 20 % RMS, the observer under 4 %
    assert rest["gimbal_duty_rms_pct"] < 4.0 if which == "observer" else rest["gimbal_duty_rms_pct"] > 15.0


def test_the_dither_scenario_is_the_default_balance_with_the_dither(root):
    table = load_table(str(root / "firmware" / "build" / "gyrocart.elf"))
    a = _with_dither(load_scenario("balance", str(root), table), table)
    b = load_scenario("balance_dither", str(root), table)
    assert a.firmware["params"] == b.firmware["params"] and a.initial == b.initial


def test_the_default_balance_runs_the_firmwares_default_compensation(root):
    """balance.toml states the firmware's defaults for every compensation parameter."""
    table = load_table(str(root / "firmware" / "build" / "gyrocart.elf"))
    p = load_scenario("balance", str(root), table).firmware["params"]
    names = ("ff_coulomb", "ff_width", "ff_viscous", "dither", "dither_ticks", "obs_hz", "obs_k5", "obs_cm",
             "obs_h", "obs_max")
    assert {n: p[n] for n in names} == {n: table[n].default for n in names}
    assert (p["obs_hz"], p["dither"]) == (160, 0)


def test_without_compensation_it_cycles(protocol_elf, hil_binary, root):
    table = load_table(protocol_elf)
    scn = load_scenario("balance_nocomp", str(root), table)
    assert all(scn.firmware["params"][n] == 0 for n in ("ff_coulomb", "ff_viscous", "dither", "obs_hz"))
    run, s, crit = _run(scn, protocol_elf, hil_binary, table)
    failed = ["%s: %s" % (n, d) for n, ok, d in crit if not ok]
    assert not failed, "; ".join(failed)
    assert s["rest"]["max_abs_phi_deg"] >= 0.3
    # the rest criterion of the default balance fails on this run: the rest test can fail
    lim = results.phi_limit_rad(scn, table, scn.make_cart())
    strict = scn.with_(criteria=dict(scn.criteria, **REST, cycle_phi_deg=0.0))
    run.scenario = strict
    crit2 = results.check_criteria(run, results.summarize(run, lim), lim)
    assert [ok for n, ok, _ in crit2 if n == "rest"] == [False]


@pytest.mark.parametrize("which", ["observer", "dither"])
def test_compensation_set_live_while_balancing(which, protocol_elf, hil_binary, root):
    """PARAM_SET of the compensation while BALANCING (LIVE class): accepted, and it takes
    effect - the cycling cart without compensation comes to rest once the observer (its
    bandwidth: the model is the cart's already) or the 0.2 N m dither is switched on."""
    table = load_table(protocol_elf)
    base = load_scenario("balance_nocomp", str(root), table)
    on = {"obs_hz": 160} if which == "observer" else {"dither": 2492, "dither_ticks": 10}
    t_set = 2.0
    scn = base.with_(serial=list(base.serial) + [{"t": t_set, "send": "params", "params": on}],
                     criteria=dict(base.criteria, rest_after_s=t_set + 3.0, cycle_phi_deg=0.0))
    run, s, crit = _run(scn, protocol_elf, hil_binary, table)
    # the scenario's parameters go at boot; ours is the one PARAM_SET reply after t_set
    sets = [(t, fr) for t, fr in run.replies if fr.type == frames.PARAM_SET | frames.REPLY and t > t_set]
    assert len(sets) == 1 and sets[0][1].payload[0] == 0, "PARAM_SET refused: %r" % (sets,)
    bal = [t for t, tm in run.telemetry if t <= sets[0][0] and frames.STATES[tm.state] == "BALANCING"]
    assert bal, "not BALANCING when the set was made"
    # without the set the same run cycles (test_without_compensation_it_cycles); with it, at rest
    assert s["rest"]["max_abs_phi_deg"] < 0.1 and s["rest"]["max_abs_alpha_deg"] < 1.0, s["rest"]
