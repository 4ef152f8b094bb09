"""The harness holds the MCU in reset for the start-up time (--reset-hold) after power-on and
after a watchdog reset, with the bridge inputs undriven meanwhile."""

import pytest

from gyrocart.hil import harness as H
from gyrocart.hil import layouts

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

BRIDGE = (H.PIN_GIMBAL_DIR | H.PIN_GIMBAL_BRAKE | H.PIN_WHEEL_DIR | H.PIN_WHEEL_BRAKE
          | H.PIN_GIMBAL_PWM | H.PIN_WHEEL_PWM)
def boots(elf, binary, hold, stop_tick_at=None, total=1_400_000, step=2000):
    """Cycles of the UART bytes that begin a frame after each (re)start, the reset cycles
    and the replies, for a run of `total` cycles in steps of `step`."""
    extra = ["--duty-sample", "0", "--reset-hold", str(hold)]
    with H.Harness(elf, pin=False, binary=binary, extra=extra) as h:
        outs, resets, first = [], [], []
        waiting = True
        while h.ideal < total:
            start = h.ideal
            pokes = [(layouts.load(elf).address("TCCR0"), 0)] if stop_tick_at is not None and start <= stop_tick_at < start + step else []
            out = h.step(step, pokes=pokes)
            outs.append((start, out))
            if out.flags & H.OUT_RESET:
                resets.append(start + out.reset_offset)
                waiting = True
            if out.uart and waiting:
                first.append(start + out.uart[0][0])
                waiting = False
        return first, resets, outs


def test_power_on_and_watchdog_reset_hold_the_mcu_for_the_start_up_time(hil_elf, hil_binary):
    hold = 65_536 + 16_384
    f0, r0, _ = boots(hil_elf, hil_binary, 0, stop_tick_at=100_000)
    f1, r1, outs = boots(hil_elf, hil_binary, hold, stop_tick_at=100_000 + hold, total=1_400_000 + 2 * hold)
    assert len(r0) == len(r1) == 1, "one watchdog reset each (none inside the long hold)"
    assert len(f0) == len(f1) == 2, "a BOOT frame at power-on and after the reset"
    # the same firmware, started `hold` cycles later each time: bit for bit shifted
    assert f1[0] - f0[0] == hold
    assert (f1[1] - r1[0]) - (f0[1] - r0[0]) == hold
    # in reset every bridge input is undriven: the bridges see only their pulls
    start, first = outs[0]
    assert first.hold_left == hold - 2000
    assert first.undriven == BRIDGE
    assert first.floating == 0, "board.h's wiring pulls every bridge input (no floating level)"
    after = [o for s, o in outs if s >= r1[0]]
    assert after[0].hold_left > 0 and after[0].undriven == BRIDGE
    running = [o for s, o in outs if r1[0] + hold + 60_000 < s]   # start-up code ran
    assert running and all(o.undriven == 0 and o.hold_left == 0 for o in running), \
        "once the firmware runs it drives every bridge input"



def test_illegal_transitions_the_firmware_counts_match_the_harness_truth(hil_elf, hil_binary):
    """Double transitions the harness puts on the gimbal pins (a position set 2 states on)
    are the firmware's illegal transitions one for one; edges faster than the encoder ISR
    can take (8 cycles apart) add to the firmware's count but not to the truth: the
    difference is what it missed.  The harness reports the edge rate it drove."""
    from gyrocart.hil.symbols import data_symbols
    addr, size = data_symbols(hil_elf)["enc_gimbal"]
    assert size in (4, 5), "enc_gimbal is a struct quad: count, state, errors (u8 or u16)"

    errors_at = layouts.load(hil_elf).member("enc_gimbal.errors")[0]

    def fw_errors(out):
        return int.from_bytes(out.watch[errors_at:size], "little")

    with H.Harness(hil_elf, pin=False, binary=hil_binary, extra=["--duty-sample", "0"],
                   watch=[(addr, size)]) as h:
        h.step(1, gimbal=[(0, 0.5)])
        h.step(400_000)
        pos = 0.5
        for _ in range(10):
            pos += 2.0
            out = h.step(16_000, gimbal=[(0, pos)])
        assert out.illegal_gimbal == 10 and fw_errors(out) == 10
        assert out.gimbal_edges == 2 and out.gimbal_min_gap == 16_000   # from the step before
        out = h.step(16_000)
        assert out.gimbal_edges == 0
        # 2000 states in 16000 cycles: an edge every 8 cycles
        out = h.step(16_000, gimbal=[(16_000, pos + 2000)])
        assert out.gimbal_edges == 2000 and 5 <= out.gimbal_min_gap <= 8   # edges land 0-3 cycles late
        out = h.step(16_000)
        assert out.illegal_gimbal == 10, "legal edges, however fast, are no illegal transitions"
        missed = fw_errors(out) - 10
        assert missed > 0, "the firmware cannot take an edge every 8 cycles: it counts double steps"
