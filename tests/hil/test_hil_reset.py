"""Watchdog, reset cause, the .noinit record, EEPROM persistence across harness runs,
and the stack paint.  The watchdog is provoked by a fault injected as a debugger would:
Timer0 stopped (TCCR0 = 0), so the tick stops and the main loop stops kicking."""

import os
import struct
import subprocess

import fwstate
import hilclient as hc
from fwstate import BOOT, TICK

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
    h.step(TICK, pokes=[(hc.io_register("TCCR0"), 0)])
    for ms in range(1, max_ms):
        r = h.step(TICK)
        if r.flags & hc.OUT_RESET:
            return ms, r
    raise AssertionError("no watchdog reset within %d ms" % max_ms)


def test_watchdog_reset_and_cause(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, ["reset_mcucsr", "reset_keep", "ticks"])
    with h:
        s = w.decode(h.step(BOOT))
        assert s["reset_mcucsr"] & PORF and s["reset_keep"]["resets"] == 0
        r = h.step(10 * TICK)
        assert r.resets == 0                      # a healthy firmware kicks the watchdog
        ms, r = watchdog_reset(h)
        assert 40 <= ms <= 80                     # WDTO_60MS: 64k cycles of the ~1 MHz WDT oscillator
        assert r.resets == 1
        s = w.decode(h.step(BOOT))
        assert s["reset_mcucsr"] == WDRF
        assert s["reset_keep"]["resets"] == 1     # the .noinit counter survived
        assert s["ticks"] > 0                     # and the firmware runs again
        r = h.step(100 * TICK)
        assert r.resets == 1 and not r.flags & hc.OUT_RESET


def test_noinit_record_survives_a_watchdog_reset(fw_elf, syms):
    """Store a record as reset_keep_store() would (data, valid, CRC), reset: it is loaded
    as valid with the same bytes.  A record with a bad CRC is dropped."""
    keep_addr, _ = syms["reset_keep"]
    data = bytes(range(0xA0, 0xA8))
    for corrupt in (False, True):
        h, w = fwstate.start(fw_elf, syms, ["reset_keep", "keep_loaded_valid"])
        with h:
            s = w.decode(h.step(BOOT))["reset_keep"]
            head = struct.pack("<HHB8s", s["magic"], s["resets"], 1, data)
            crc = crc_ccitt(head) ^ (0x0100 if corrupt else 0)
            rec = head + struct.pack("<H", crc)
            h.step(TICK, pokes=[(keep_addr + i, b) for i, b in enumerate(rec)])
            watchdog_reset(h)
            s = w.decode(h.step(BOOT))
        kept = s["reset_keep"]
        if corrupt:
            assert s["keep_loaded_valid"] == 0
            assert kept["valid"] == 0 and kept["data"] == bytes(8) and kept["resets"] == 0
        else:
            assert s["keep_loaded_valid"] == 1
            assert kept["valid"] == 1 and kept["data"] == data and kept["resets"] == 1


def test_eeprom_persists_between_runs(fw_elf, syms, tmp_path):
    """The firmware counts watchdog resets in EEPROM bytes 4094-4095 (main loop, byte by
    byte); the harness keeps the EEPROM in a file between runs, like the chip."""
    ee = tmp_path / "eeprom.bin"
    for run in (1, 2):
        h, w = fwstate.start(fw_elf, syms, ["ticks"], eeprom=ee)
        with h:
            h.step(BOOT)
            watchdog_reset(h)
            h.step(50 * TICK)          # two 8.5 ms writes
        data = ee.read_bytes()
        assert len(data) == 4096
        assert data[4094:4096] == struct.pack("<H", run)
        assert data[:4094] == b"\xff" * 4094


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
    h = hc.Hil(fw_elf, watch=[(end, RAMEND + 1 - end)])
    with h:
        r = h.step(BOOT)
        r = h.step(20 * TICK, tilt=[(20 * TICK, 50.0)], uart=[(0, 0x55)])
    ram = r.watch[0]
    used = len(ram) - next(i for i, b in enumerate(ram) if b != 0xC5)
    assert ram[0] == 0xC5 and ram[len(ram) // 2] == 0xC5     # painted, far from the stack
    assert 30 < used < 400                                   # main + tick + a nested ISR


def test_inputs_keep_working_across_a_watchdog_reset(fw_elf, syms):
    """After a reset the harness must restore the driven pin levels (simavr zeroes PINx)
    and re-arm its edge timers: the restarted firmware counts from the real encoder state
    without errors, and Timer2 counts tach pulses again."""
    h, w = fwstate.start(fw_elf, syms, ["enc_tilt", "enc_gimbal", "tach_last", "reset_mcucsr"])
    with h:
        h.step(BOOT)
        h.step(4 * TICK, tilt=[(4 * TICK, 37.5)], gimbal=[(4 * TICK, -18.5)], wheel=[(4 * TICK, 20.0)])
        s = w.decode(h.step(TICK))
        assert s["enc_tilt"]["count"] == 37 and s["enc_gimbal"]["count"] == -19
        watchdog_reset(h)
        s = w.decode(h.step(BOOT))
        assert s["reset_mcucsr"] == WDRF
        assert s["enc_tilt"] == {"count": 0, "state": [0, 1, 3, 2][37 % 4], "errors": 0}
        t0 = s["tach_last"]
        h.step(4 * TICK, tilt=[(4 * TICK, 47.5)], gimbal=[(4 * TICK, -8.5)], wheel=[(4 * TICK, 50.0)])
        s = w.decode(h.step(2 * TICK))
        assert (s["enc_tilt"]["count"], s["enc_tilt"]["errors"]) == (10, 0)
        assert (s["enc_gimbal"]["count"], s["enc_gimbal"]["errors"]) == (10, 0)
        assert (s["tach_last"] - t0) % 256 == 30
