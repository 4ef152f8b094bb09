"""Fault injection: the faults the scenario runner cannot inject, on the real firmware in the
harness with the tilt held (tests/harness/link.py's Cart; no plant): the firmware is brought
to BALANCING with its gains at 0 and M_2 = 300, so the gimbal duty is exactly 300 - a
known drive whose stop is visible - and then:

  illegal_transitions  tilt positions set at once 2 states away (an edge pair a real
                       encoder cannot make: a glitch) in consecutive ticks; one is
                       counted and tolerated, more than enc_err_max (10) latch ENC_TILT
  brownout             a reset while balancing with MCUCSR = BORF as the firmware reads
                       it: simavr has no brown-out detector, so this is a watchdog reset
                       (Timer0 stopped) whose MCUCSR is overwritten with BORF by a poke
                       at most 64 cycles after the reset, long before the start-up code
                       reads it - the firmware's reaction to a BORF reset, not a
                       simulated supply dip
  host_vanishes_set    the host sends the first half of a PARAM_SET (M_2 = 0) and is gone
  host_vanishes_stream telemetry streaming at 100 Hz, the host sends half a TELEM_RATE(0)
                       and is gone
"""

from dataclasses import dataclass, field

from reliability import paths  # noqa: F401

import hilclient as hc  # noqa: E402
import link  # noqa: E402
from fwstate import TICK  # noqa: E402
from gyrocart.protocol import messages  # noqa: E402

M2 = 300
BORF, WDRF = 0x04, 0x08
F_ENC_TILT = 0x0010


@dataclass
class CartFault:
    name: str
    injected: str
    expected: str
    checks: list = field(default_factory=list)
    observed: str = ""

    @property
    def ok(self):
        return bool(self.checks) and all(ok for _, ok, _ in self.checks)


def _driving(c):
    """The gimbal bridge drives: PWM high time > 0 and BRAKE low (hil_proto.h HIL_PIN_GIMBAL_BRAKE)."""
    return c.last.gimbal_high > 0 and not c.last.pins & 0x02


def _start(elf, syms):
    c = link.Cart(elf, syms, ["last_out"])
    c.boot()
    tab = link.balancing(c, gains_zero=True, m2=M2)
    c.step(5 * TICK)
    return c, tab


def illegal_transitions(elf, syms):
    r = CartFault("illegal_transitions", "1, then 11 more 2-state jumps of the tilt position "
                  "(one per tick)", "one glitch: counted, BALANCING kept, drive unchanged; "
                  "> enc_err_max: ENC_TILT latched (FAULT), gimbal safe within one control period")
    c, tab = _start(elf, syms)
    with c:
        pos = c.tilt
        before = c.status().encoder_errors
        pos += 2
        c.step(TICK, tilt=[(0, pos)])
        c.step(20 * TICK)
        st = c.status()
        r.checks.append(("one glitch counted", st.encoder_errors == before + 1,
                         "encoder_errors %d -> %d" % (before, st.encoder_errors)))
        r.checks.append(("one glitch tolerated", st.state == 3 and _driving(c),
                         "state %d, gimbal high %d" % (st.state, c.last.gimbal_high)))
        latency = None
        for k in range(11):
            pos += 2 if k % 2 == 0 else -2
            c.step(TICK, tilt=[(0, pos)])
        # the eleventh: from here the firmware may have seen > enc_err_max
        for n in range(1, 6):
            if not _driving(c):
                latency = n - 1
                break
            c.step(TICK)
        st = c.status()
        r.checks.append(("ENC_TILT latched, FAULT", st.state == 5 and bool(st.faults & F_ENC_TILT),
                         "state %d faults 0x%04x, encoder_errors %d" % (st.state, st.faults, st.encoder_errors)))
        r.checks.append(("gimbal safe within one control period", latency is not None and latency <= 1,
                         "safe %s tick(s) after the step with the last glitch" % latency))
        c.step(50 * TICK)
        r.checks.append(("gimbal still safe 50 ms later", not _driving(c), ""))
        r.observed = "%d errors counted; gimbal safe at the end of the step %s after the last" % (
            st.encoder_errors, latency)
    return r


def brownout(elf, syms):
    r = CartFault("brownout", "reset while balancing, MCUCSR = BORF when the firmware reads it "
                  "(watchdog reset relabelled by a poke; simavr has no BOD)",
                  "BOOT and STATUS report BORF; rule R4: BALANCING resumed from the .noinit record")
    c, tab = _start(elf, syms)
    with c:
        c.step(TICK, pokes=[(hc.io_register(elf, "TCCR0"), 0)])
        c.step(35 * TICK)                    # WDTO_60MS: not before ~40 ms
        n = 0
        while not c.last.flags & hc.OUT_RESET:
            c.step(64)
            n += 1
            if n > 100000:
                raise AssertionError("no watchdog reset")
        c.step(64, pokes=[(hc.io_register(elf, "MCUCSR"), BORF)])
        c.boot()
        c.step(20 * TICK)
        st = c.status()
        boots = c.of_type(messages.Boot)
        r.checks.append(("BOOT frame reports BORF", len(boots) == 2 and boots[-1].reset_cause == BORF,
                         "causes %s" % [b.reset_cause for b in boots]))
        r.checks.append(("STATUS counts one brown-out", st.resets.get("bor") == 1 and st.reset_cause == BORF,
                         "resets %s, cause 0x%02x" % (st.resets, st.reset_cause)))
        r.checks.append(("BALANCING resumed (R4), tilt reference restored", st.state == 3 and st.tilt_ref == 2,
                         "state %d, tilt_ref %d" % (st.state, st.tilt_ref)))
        m2 = c.ask(messages.param_get, [tab["m2"].id]).raw(tab.params)[tab["m2"].id]
        r.observed = ("state %d, tilt_ref %d after the BORF reset; parameters from the EEPROM again "
                      "(unsaved m2 = %d became %d)" % (st.state, st.tilt_ref, M2, m2))
    return r


def host_vanishes_set(elf, syms):
    r = CartFault("host_vanishes_set", "first half of a PARAM_SET (m2 = 0), then silence",
                  "nothing applied: M_2 and the drive unchanged, BALANCING kept; the next host is answered")
    c, tab = _start(elf, syms)
    with c:
        frame = messages.param_set(200, [(tab["m2"].id, 0)])
        c.send(frame[:len(frame) // 2])
        high = c.last.gimbal_high
        c.step(200 * TICK)
        r.checks.append(("drive unchanged", c.last.gimbal_high == high and _driving(c),
                         "gimbal high %d -> %d" % (high, c.last.gimbal_high)))
        got = c.ask(messages.param_get, [tab["m2"].id]).raw(tab.params)[tab["m2"].id]
        r.checks.append(("m2 unchanged", got == M2, "m2 = %d" % got))
        st = c.status()
        r.checks.append(("BALANCING, next host answered", st.state == 3, "state %d" % st.state))
        r.checks.append(("the half frame counted as a framing error", st.frame_errors >= 1,
                         "frame_errors %d" % st.frame_errors))
        r.observed = "m2 %d, frame_errors %d" % (got, st.frame_errors)
    return r


def host_vanishes_stream(elf, syms):
    r = CartFault("host_vanishes_stream", "telemetry at 100 Hz; half a TELEM_RATE(0), then silence",
                  "telemetry goes on at 100 Hz, BALANCING and the drive kept")
    c, tab = _start(elf, syms)
    with c:
        rr = c.ask(messages.telem_rate, 100)
        r.checks.append(("stream started", rr.status == 0, str(rr)))
        frame = messages.telem_rate(201, 0)
        c.send(frame[:4])
        n0 = len(c.of_type(messages.Telemetry))
        c.step(500 * TICK)
        n = len(c.of_type(messages.Telemetry)) - n0
        r.checks.append(("telemetry goes on (~50 frames in 0.5 s)", 48 <= n <= 51, "%d frames" % n))
        st = c.status()
        r.checks.append(("BALANCING, drive kept", st.state == 3 and _driving(c), "state %d" % st.state))
        r.observed = "%d telemetry frames in the 0.5 s after the host left" % n
    return r


CHECKS = (illegal_transitions, brownout, host_vanishes_set, host_vanishes_stream)


def run_all(elf=paths.FW_ELF):
    syms = hc.symbols(elf)
    return [f(elf, syms) for f in CHECKS]
