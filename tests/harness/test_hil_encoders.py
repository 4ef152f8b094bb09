"""Quadrature and index decoding by the real firmware, edges placed at exact cycles by the harness.

Positions are in quadrature states (x4 counts); the firmware's count starts at 0 from the
state the pins are in when enc_init() runs, so count = state - initial state.
"""

import pytest

import fwstate
from fwstate import TICK

NAMES = ["enc_tilt", "enc_gimbal", "enc_tilt_at_index", "enc_index_seen", "timing", "ticks"]


def ramp(h, w, ch, start, stop, cycles_per_edge, step=TICK):
    """Move channel ch linearly from start to stop (states) at one edge per cycles_per_edge
    cycles, split into steps; then one idle tick so edges due at the last cycle are counted."""
    total = int(round(abs(stop - start) * cycles_per_edge))
    done, last = 0, None
    while done < total:
        n = min(step, total - done)
        done += n
        pos = start + (stop - start) * done / total
        last = h.step(n, **{ch: [(n, pos)]})
    return w.decode(h.step(TICK))


def test_tilt_and_gimbal_count_both_directions(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, NAMES)
    with h:
        fwstate.boot(h, w, tilt=[(0, 0.5)], gimbal=[(0, 0.5)])
        s = ramp(h, w, "tilt", 0.5, 300.5, 1000)
        assert (s["enc_tilt"]["count"], s["enc_tilt"]["errors"]) == (300, 0)
        s = ramp(h, w, "tilt", 300.5, -120.5, 700)
        assert (s["enc_tilt"]["count"], s["enc_tilt"]["errors"]) == (-121, 0)
        s = ramp(h, w, "gimbal", 0.5, -250.5, 900)
        assert (s["enc_gimbal"]["count"], s["enc_gimbal"]["errors"]) == (-251, 0)
        s = ramp(h, w, "gimbal", -250.5, 40.5, 600)
        assert (s["enc_gimbal"]["count"], s["enc_gimbal"]["errors"]) == (40, 0)
        # the other encoder did not move
        assert s["enc_tilt"]["count"] == -121


def test_fast_edges_on_both_encoders_across_ticks(fw_elf, syms):
    """Both encoders moving at once, 1 edge per 700 and 900 cycles each (~40k edges/s in
    all, about 4x the cart's fastest), for 20 ticks: every edge lands somewhere in the
    tick's period, including while the tick runs; none may be lost or misdecoded."""
    h, w = fwstate.start(fw_elf, syms, NAMES)
    with h:
        base = w.decode(fwstate.boot(h, w))
        t, g = 0.0, 0.0
        for _ in range(20):
            t += TICK / 700
            g -= TICK / 900
            r = h.step(TICK, tilt=[(TICK, t)], gimbal=[(TICK, g)])
        s = w.decode(h.step(TICK))
        assert s["enc_tilt"] == {"count": int(t // 1), "state": [0, 1, 3, 2][int(t // 1) % 4], "errors": 0}
        assert s["enc_gimbal"]["count"] == int(g // 1) and s["enc_gimbal"]["errors"] == 0
        # The tick was interrupted by edges (it got longer than when idle) and still kept time.
        assert s["timing"]["cycles_max"] > base["timing"]["cycles_max"]
        assert s["timing"]["late"] == 0 and s["timing"]["overruns"] == 0
        assert s["ticks"] - base["ticks"] == 21


def test_burst_of_fast_edges(fw_elf, syms):
    """A short burst at 250 cycles per edge (64k edges/s on one encoder)."""
    h, w = fwstate.start(fw_elf, syms, NAMES)
    with h:
        fwstate.boot(h, w)
        s = ramp(h, w, "tilt", 0.0, 500.0, 250)
        assert (s["enc_tilt"]["count"], s["enc_tilt"]["errors"]) == (500, 0)


def test_double_transition_is_counted_as_error(fw_elf, syms):
    """A jump of two states at once (offset-0 sample) cannot be decoded: error, no count."""
    h, w = fwstate.start(fw_elf, syms, NAMES)
    with h:
        fwstate.boot(h, w)
        s = w.decode(h.step(TICK, tilt=[(0, 2.5)]))
        assert s["enc_tilt"]["errors"] == 1 and s["enc_tilt"]["count"] == 0


@pytest.mark.parametrize("index_state", [1, 2, 3])
def test_an_index_edge_in_another_ab_state_is_not_latched(fw_elf, syms, index_state):
    """The index is gated with A low, B low (TILT_INDEX_AB, state 0).  Here the harness
    raises it in state 1, 2 or 3 instead - to the firmware a glitch on the index line
    (INT0 is sensed asynchronously: a spike is an edge): never latched, counted in
    enc_index_rejected."""
    h, w = fwstate.start(fw_elf, syms, NAMES + ["enc_index_rejected"],
                         extra_args=["--index-state", str(index_state)])
    with h:
        s = w.decode(fwstate.boot(h, w, tilt=[(0, -10.5)]))
        s = ramp(h, w, "tilt", -10.5, 30.5, 500)
        s = ramp(h, w, "tilt", 30.5, -5.5, 500)
        assert s["enc_index_seen"] == 0 and s["enc_index_rejected"] == 2
        assert s["enc_tilt"]["count"] == 5 and s["enc_tilt"]["errors"] == 0


def test_index_latches_the_upright_count_from_both_sides(fw_elf, syms):
    """The index is high in tilt state 0 (--index-state 0).  Starting in state -11, the
    firmware's count is state + 11, so crossing into state 0 must latch 11, from below
    and from above."""
    h, w = fwstate.start(fw_elf, syms, NAMES)
    with h:
        s = w.decode(fwstate.boot(h, w, tilt=[(0, -10.5)]))
        assert s["enc_index_seen"] == 0
        s = ramp(h, w, "tilt", -10.5, 30.5, 500)
        assert s["enc_index_seen"] == 1 and s["enc_tilt_at_index"] == 11
        assert s["enc_tilt"]["count"] == 41
        s = ramp(h, w, "tilt", 30.5, -5.5, 500)
        assert s["enc_index_seen"] == 2 and s["enc_tilt_at_index"] == 11
        assert s["enc_tilt"]["count"] == 5 and s["enc_tilt"]["errors"] == 0


@pytest.mark.parametrize("stall", [54000, 65536 + TICK, 144000])
def test_overload_is_reported_as_missed_deadlines(fw_elf, syms, stall):
    """Edges faster than the decoder can take (one per 90 cycles) starve the tick (the
    encoder interrupts have the higher priority): the firmware must notice and count a
    late tick - also when the stall is longer than the 16-bit interval range of Timer3
    (4.1 ms; 65536 + 16000 cycles reads as an on-time interval modulo 2^16) - and its
    snapshot must tell app_tick (tick_sensors.deadline_missed), then clear again."""
    h, w = fwstate.start(fw_elf, syms, NAMES + ["tick_in"])
    with h:
        fwstate.boot(h, w)
        s = w.decode(h.step(4 * TICK + 5000))
        assert s["tick_in"]["deadline_missed"] == 0 and s["timing"]["late"] == 0
        ticks0 = s["ticks"]
        s = w.decode(h.step(stall, tilt=[(stall, stall / 90)]))
        assert s["ticks"] - ticks0 <= 1               # the tick was starved
        # the late tick finds out at its end; the next tick's snapshot carries it (and
        # the one after, if the late tick also ran into the next period: an overrun)
        flags = [w.decode(h.step(TICK // 8))["tick_in"]["deadline_missed"] for _ in range(32)]
        s = w.decode(h.step(TICK))
        # the late tick; and the next one too if the late one ran past the next compare
        # match (an overrun: that match is dropped, the next tick comes up to a period
        # later) - which depends on where in a period the stall ended
        late = s["timing"]["late"]
        assert 1 <= late <= 1 + s["timing"]["overruns"]
        ones = [i for i, f in enumerate(flags) if f]
        assert ones and ones == list(range(ones[0], ones[-1] + 1))     # one stretch
        assert 7 <= len(ones) <= 9 + 8 * s["timing"]["overruns"]     # steps of 1/8 tick
        assert flags[-1] == 0
        assert s["enc_tilt"]["errors"] > 0            # and the decoder could not keep up
        s = w.decode(h.step(4 * TICK))
        assert s["tick_in"]["deadline_missed"] == 0 and s["timing"]["late"] == late
