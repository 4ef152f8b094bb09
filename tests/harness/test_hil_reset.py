"""Watchdog, reset cause, the .noinit record, EEPROM persistence across harness runs,
and the stack paint.  The watchdog is provoked by a fault injected as a debugger would:
Timer0 stopped (TCCR0 = 0), so the tick stops and the main loop stops kicking."""

import os
import struct
import subprocess

import pytest

import fwstate
import hilclient as hc
import link
from fwstate import BOOT, TICK
from gyrocart.hil import layouts
from gyrocart.protocol import messages

RAMEND = 0x10FF
WDRF, PORF = 0x08, 0x01


def crc_ccitt(data, crc=0xFFFF):
    """avr-libc's _crc_ccitt_update (reflected polynomial 0x8408)."""
    for b in data:
        b ^= crc & 0xFF
        b = (b ^ (b << 4)) & 0xFF
        crc = ((b << 8) | (crc >> 8)) ^ (b >> 4) ^ (b << 3)
        crc &= 0xFFFF
    return crc


def watchdog_reset(h, max_ms=200):
    """Stop the tick; return (ms until the reset, result of the resetting step)."""
    h.step(TICK, pokes=[(hc.io_register(h.elf, "TCCR0"), 0)])
    for ms in range(1, max_ms):
        r = h.step(TICK)
        if r.flags & hc.OUT_RESET:
            return ms, r
    raise AssertionError("no watchdog reset within %d ms" % max_ms)


def test_watchdog_reset_and_cause(fw_elf, syms):
    with link.Cart(fw_elf, syms, ["reset_mcucsr", "reset_keep"]) as c:
        s = c.boot()
        assert s["reset_mcucsr"] & PORF and s["reset_keep"]["resets"] == 0
        c.step(10 * TICK)
        assert c.last.resets == 0                 # a healthy firmware kicks the watchdog
        ms = c.watchdog_reset()
        assert 40 <= ms <= 80                     # WDTO_60MS: 64k cycles of the ~1 MHz WDT oscillator
        assert c.last.resets == 1
        s = c.boot()
        assert s["reset_mcucsr"] == WDRF
        assert s["reset_keep"]["resets"] == 1     # the .noinit counter survived
        c.step(100 * TICK)
        assert c.last.resets == 1 and not c.last.flags & hc.OUT_RESET
        # the firmware reports it: a BOOT frame per start, the cause, the count by cause
        boots = c.of_type(messages.Boot)
        assert [b.reset_cause for b in boots] == [PORF, WDRF]
        st = c.status()
        assert st.reset_cause == WDRF and (st.resets["por"], st.resets["wdt"]) == (1, 1)


def keep_crc_ok(keep):
    return keep["crc"] == crc_ccitt(struct.pack("<HHB", keep["magic"], keep["resets"], keep["valid"]) +
                                    bytes(keep["data"]))


def test_noinit_record_crc_right_after_every_store(fw_elf, syms):
    """The tick stores the record every 8th tick, copy and CRC in one pass from a cached
    CRC state of the header (drv/reset.c): after every tick the kept CRC is the CRC of the
    whole record - while the angles change every store, while nothing changes, and across
    state changes (DISARM, ARM)."""
    with link.Cart(fw_elf, syms, ["reset_keep", "last_out"]) as c:
        c.boot()
        link.balancing(c)
        seen = set()
        for k in range(120):
            # tilt and gimbal moving for 40 ticks, then held still, then moving again
            moving = k < 40 or k >= 80
            s = c.step(TICK, tilt=0.5 + (k % 7) * 0.4 if moving else None,
                       gimbal=(k % 11) * 2.0 if moving else None)
            assert keep_crc_ok(s["reset_keep"]), k
            seen.add(s["reset_keep"]["data"])
        assert len(seen) > 5                               # the record did change
        for req, state in ((messages.disarm, 2), (messages.arm, 3)):
            r = c.ask(req)
            assert r.state == state, r
            for k in range(20):
                s = c.step(TICK)
                assert keep_crc_ok(s["reset_keep"]), (state, k)
                seen.add(s["reset_keep"]["data"])
        assert len(seen) > 7                               # and with the state


def test_noinit_record_survives_a_watchdog_reset(fw_elf, syms):
    """The firmware keeps its recovery record (recovery.h) in the .noinit struct of
    reset.c.  Stop the tick (no more stores), reset: the record is loaded as valid,
    byte for byte, and the firmware acts on it - a cart that was balancing balances on
    (rule R4, tilt reference restored).  The same record with one bit flipped fails its
    CRC and is dropped: the firmware starts in INIT with no record."""
    keep_addr, _ = syms["reset_keep"]
    lay = layouts.load(fw_elf)
    data_at, crc_at = lay.member("reset_keep.data")[0], lay.member("reset_keep.crc")[0]
    for corrupt in (False, True):
        with link.Cart(fw_elf, syms, ["reset_keep", "keep_loaded_valid", "last_out"]) as c:
            c.boot()
            link.balancing(c)
            c.step(20 * TICK)
            # stop the tick; one tick later a running tick has finished: no store follows
            c.step(TICK, pokes=[(hc.io_register(fw_elf, "TCCR0"), 0)])
            before = c.step(TICK)["reset_keep"]
            # the firmware stored it (every 8th tick) with the CRC reset.c computes
            assert before["valid"] == 1 and before["crc"] == crc_ccitt(c.raw("reset_keep")[:crc_at])
            # flip a bit of the record, or not, and wait for the watchdog
            c.watchdog_reset(then=[(keep_addr + data_at, before["data"][0] ^ 0x10)] if corrupt else [])
            s = c.boot()
            kept = s["reset_keep"]
            if corrupt:
                assert s["keep_loaded_valid"] == 0 and kept["resets"] == 0
                assert s["last_out"]["state"] == 0                     # INIT
                assert c.status().tilt_ref == 0
            else:
                assert s["keep_loaded_valid"] == 1 and kept["resets"] == 1
                assert kept["data"] == before["data"]     # the first store comes at tick 5 (app.c)
                assert s["ticks"] < 5
                assert s["last_out"]["state"] == 3                     # BALANCING again
                assert c.status().tilt_ref == 2                        # restored from the record


def test_parameters_persist_through_save_reboot_read_three_times(fw_elf, syms, tmp_path):
    """PARAM_SAVE writes the EEPROM through eeprom_io (one byte per main-loop pass,
    never waiting); the harness keeps the EEPROM in a file between runs, as the chip
    keeps it across power cycles.  Save, reboot, read - three times in a row, a new
    value each time (the A/B slots alternate, so the third save reuses slot A).  The
    power-on counter the firmware keeps in the last EEPROM bytes counts the runs."""
    ee = tmp_path / "eeprom.bin"
    values = [17, -5, 123]
    for run, value in enumerate(values + [None], start=1):
        with link.Cart(fw_elf, syms, eeprom=ee) as c:
            c.boot()
            tab = link.table(c)
            pid = tab["tilt_trim"].id
            st = c.status()
            assert st.resets["por"] == run
            got = c.ask(messages.param_get, [pid]).raw(tab.params)[pid]
            if run == 1:
                assert st.booted_with_defaults and got == tab["tilt_trim"].default
            else:
                assert not st.booted_with_defaults and got == values[run - 2]
                assert (st.ee_seq, st.ee_slot) == (run - 1, (run - 2) % 2)
            if value is None:
                break
            link.set_params(c, tab, {"tilt_trim": value})
            r = c.ask(messages.param_save, max_ticks=40, cycles=50 * TICK)
            assert (r.status, r.slot, r.seq) == (0, (run - 1) % 2, run)
            # the reset counter's bytes go out after the save, once the supply has been
            # up for EE_SETTLE_TICKS (1 s)
            c.until(lambda c: c.state["ticks"] > 1000, 12, cycles=100 * TICK)
            c.step(20 * TICK)
        data = ee.read_bytes()
        assert len(data) == 4096
        assert struct.unpack_from("<H", data, 4096 - 10)[0] == run       # resets_por


def test_bad_eeprom_image_is_refused(fw_elf, hil_bin, tmp_path):
    ee = tmp_path / "short.bin"
    ee.write_bytes(b"\x00" * 100)
    p = subprocess.run([hil_bin, "--eeprom", str(ee), str(fw_elf)], input=b"",
                       capture_output=True, timeout=30)
    assert p.returncode == 2
    assert b"exactly 4096 bytes" in p.stderr
    assert ee.read_bytes() == b"\x00" * 100      # left alone


def test_stack_is_painted_and_high_water_is_plausible(fw_elf, syms):
    end, _ = syms["_end"]
    h = hc.Harness(fw_elf, watch=[(end, RAMEND + 1 - end)], pin=False)
    with h:
        r = h.step(BOOT)
        r = h.step(20 * TICK, tilt=[(20 * TICK, 50.0)], uart=[(0, 0x55)])
    ram = r.watch
    used = len(ram) - next(i for i, b in enumerate(ram) if b != 0xC5)
    assert ram[0] == 0xC5 and ram[len(ram) // 2] == 0xC5     # painted, far from the stack
    assert 30 < used < 400                                   # main + tick + a nested ISR


def test_inputs_keep_working_across_a_watchdog_reset(fw_elf, syms):
    """After a reset the harness must restore the driven pin levels (simavr zeroes PINx)
    and re-arm its edge timers: the restarted firmware counts from the real encoder state
    without errors, and Timer2 counts tach pulses again."""
    h, w = fwstate.start(fw_elf, syms, ["enc_tilt", "enc_gimbal", "tach_last", "reset_mcucsr"])
    with h:
        fwstate.boot(h, w)
        h.step(4 * TICK, tilt=[(4 * TICK, 37.5)], gimbal=[(4 * TICK, -18.5)], wheel=[(4 * TICK, 20.0)])
        s = w.decode(h.step(TICK))
        assert s["enc_tilt"]["count"] == 37 and s["enc_gimbal"]["count"] == -19
        watchdog_reset(h)
        s = w.decode(fwstate.boot(h, w))
        assert s["reset_mcucsr"] == WDRF
        assert s["enc_tilt"] == {"count": 0, "state": [0, 1, 3, 2][37 % 4], "errors": 0}
        t0 = s["tach_last"]
        h.step(4 * TICK, tilt=[(4 * TICK, 47.5)], gimbal=[(4 * TICK, -8.5)], wheel=[(4 * TICK, 50.0)])
        s = w.decode(h.step(2 * TICK))
        assert (s["enc_tilt"]["count"], s["enc_tilt"]["errors"]) == (10, 0)
        assert (s["enc_gimbal"]["count"], s["enc_gimbal"]["errors"]) == (10, 0)
        assert (s["tach_last"] - t0) % 256 == 30


def _save_a_record(fw_elf, syms, ee):
    """Leave a valid parameter record in the EEPROM image (start-up then reads and checks
    it: about 12 ms, against about 4 ms with a blank EEPROM)."""
    with link.Cart(fw_elf, syms, eeprom=ee) as c:
        c.boot()
        r = c.ask(messages.param_save, max_ticks=40, cycles=50 * TICK)
        assert (r.status, r.slot) == (0, 0)


@pytest.mark.parametrize("delay_ms", [2, 6, 11])
def test_a_request_during_the_restart_after_a_watchdog_reset_is_answered(fw_elf, syms, tmp_path,
                                                                           delay_ms):
    """A watchdog reset with a record in the EEPROM, then a STATUS frame arriving while the
    firmware restarts.  After a watchdog reset simavr 1.6 re-arms the watchdog at its
    shortest timeout (16 ms) and applies the firmware's WDTO_60MS only at the next kick; the
    first main-loop kick came after the start-up (12 ms) and the request's stack scans
    (2 x 2 ms), so the watchdog reset the MCU a second time: request lost, the count of that
    reset lost.  The harness now turns the watchdog off after every reset, as the chip does
    (hil_lockstep.c wdt_off_cb), so the firmware's wdt_enable() takes effect at once, here with no
    start-up hold.  Also: the counts are right at once, though the EEPROM gets them only
    after EE_SETTLE_TICKS."""
    ee = tmp_path / "eeprom.bin"
    _save_a_record(fw_elf, syms, ee)
    with link.Cart(fw_elf, syms, eeprom=ee) as c:
        c.boot()
        c.step(5 * TICK)
        c.watchdog_reset()                         # returns with the step that reset
        c.step(delay_ms * TICK)
        c.send(messages.status(0x77))
        for _ in range(100):
            c.step(TICK)
            assert not c.last.flags & hc.OUT_RESET, "a second reset while restarting"
        replies = [f for raw, f in zip(c.raw_frames, c.frames) if raw.type == 0x82 and raw.seq == 0x77]
        assert len(replies) == 1
        assert [b.reset_cause for b in c.of_type(messages.Boot)] == [PORF, WDRF]
        # the saving run's power-on ended within 1 s: never written, not counted
        assert (replies[0].resets["por"], replies[0].resets["wdt"]) == (1, 1)


def test_every_reset_is_counted_though_the_eeprom_waits(fw_elf, syms, tmp_path):
    """The reset counters reach the EEPROM only after EE_SETTLE_TICKS (1 s) of uptime, not
    at a supply that may just have come back; two watchdog resets in a row, each long
    before that, are both counted (the counts are kept in .noinit RAM meanwhile), and the
    EEPROM gets all of them once the firmware has run for 1 s."""
    ee = tmp_path / "eeprom.bin"
    with link.Cart(fw_elf, syms, eeprom=ee) as c:
        c.boot()
        c.step(400 * TICK)
    assert ee.read_bytes()[-10:] == b"\xff" * 10              # nothing written within 0.4 s
    with link.Cart(fw_elf, syms, eeprom=ee) as c:
        c.boot()
        c.watchdog_reset()
        c.boot()
        c.step(30 * TICK)
        c.watchdog_reset()
        c.boot()
        st = c.status()
        assert (st.resets["por"], st.resets["wdt"]) == (1, 2)   # the first power-on < 1 s: lost
        c.until(lambda c: c.state["ticks"] > 1000, 12, cycles=100 * TICK)
        c.step(100 * TICK)                                       # 4 bytes, one per pass
    data = ee.read_bytes()
    assert struct.unpack_from("<5H", data, 4096 - 10) == (1, 0xFFFF, 0xFFFF, 2, 0xFFFF)
