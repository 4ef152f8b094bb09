"""The harness's --profile (hil/profile.c): what it counts must agree with the firmware.
No speed is asserted here (the figures are reported by `make hil-profile`)."""

import os
import sys

import hilclient as hc
import link
from fwstate import TICK

sys.path.insert(0, os.path.dirname(hc.__file__))
import profile_report  # noqa: E402


def test_profile_counts_every_tick_and_nests_the_calls(fw_elf, syms, tmp_path):
    path = tmp_path / "p.txt"
    with link.Cart(fw_elf, syms, ["timing"], extra_args=["--profile", str(path)]) as c:
        c.boot()
        c.step(20 * TICK + TICK // 2)        # ends between ticks
        ticks = c.state["ticks"]
    n, cyc = profile_report.load(path)
    assert n == ticks
    names = {}
    funcs = profile_report.functions(fw_elf)
    for (kind, addr), v in cyc.items():
        for start, end, name in funcs:
            if start <= addr < end:
                names[(kind, name)] = names.get((kind, name), 0) + v
    tick_total = cyc[("incl", 15 * 4)]
    # the tick ISR contains app_tick, which contains cart_tick; self <= inclusive
    assert names[("incl", "cart_tick")] < names[("incl", "app_tick")] < tick_total
    assert names[("self", "cart_tick")] <= names[("incl", "cart_tick")]
    # every cycle charged to the tick is charged to exactly one address
    assert sum(v for (kind, _), v in cyc.items() if kind == "self") == tick_total


def test_motor_commit_instant_does_not_move(fw_elf, syms, tmp_path):
    """motors_commit() runs with interrupts still off at a fixed point of the tick and
    takes the same cycles for any command: the TCCR1A write (the instant the outputs
    change) is at one and the same offset from the tick's entry in every tick - through
    INIT, SPINUP, READY, BALANCING with several duties and signs, DISARM - although
    protocol bytes and gimbal encoder edges arrive at every phase of the tick."""
    from gyrocart.protocol import messages

    path = tmp_path / "p.txt"
    with link.Cart(fw_elf, syms, ["last_out"], extra_args=["--profile", str(path)]) as c:
        c.boot()
        tab = link.balancing(c, gains_zero=True, m2=300)
        g, k = 0.5, 0
        for m2, sign in ((-500, 1), (0, 1), (799, 1), (200, -1)):
            # gmotor_sign is of class idle: set in READY (a DISARM and an ARM more)
            link.set_params_rearmed(c, tab, {"m2": m2, "gmotor_sign": sign})
            for _ in range(20):
                # 7.3 edges per tick, back and forth: edges fall at every phase
                k += 1
                g = 0.5 + (k * 7.3) % 30.0
                c.step(TICK, gimbal=g)
            assert c.state["last_out"]["state"] == 3
        c.ask(messages.disarm)
        c.step(10 * TICK)
        c.ask(messages.disarm)
        c.step(10 * TICK)
        assert c.state["last_out"]["state"] == 0
        ticks = c.state["ticks"]
    n, cyc = profile_report.load(path)
    offsets = profile_report.commit_offsets(cyc)
    assert sum(offsets.values()) == n >= ticks           # one commit per tick
    assert len(offsets) == 1, offsets
