"""Every counter the firmware reports saturates (docs/protocol.md, STATUS): set next
to its top by a poke, as a debugger would, one more event leaves it at the top
instead of wrapping to a small number that reads as "almost nothing happened".

The driver counters behind STATUS are checked here, on the real image: the UART's
(through the sum STATUS reports), the deadline misses, the reset counters in the
EEPROM and the .noinit reset count.  The logic's own counters (crc_errors,
frame_errors, telem_dropped, the encoder error totals) are checked by the host C
tests (tests/firmware/unit).  simavr raises neither a framing error nor a data overrun, so the
USART's FE/DOR increments themselves cannot be provoked here: they use the same
SAT_INC16 (logic/saturate.h) as the ring-overflow count."""

import struct

import hilclient as hc
import link
from gyrocart.hil import layouts
from fwstate import TICK
from test_hil_reset import crc_ccitt

TOP = 0xFFFF


def u16(v):
    return list(struct.pack("<H", v))


def pokes16(addr, value):
    lo, hi = u16(value)
    return [(addr, lo), (addr + 1, hi)]


def test_uart_counters_saturate_in_status(fw_elf, syms):
    """uart_overruns is DOR plus ring overflows: the sum saturates, it does not wrap
    (0xFFF0 + 0x20 read as 16)."""
    base, _ = syms["uart_st"]          # struct uart_stats: framing, overrun, rx_full (u16 each)
    lay = layouts.load(fw_elf)
    framing, overrun, rx_full = (base + lay.member("uart_st." + m)[0] for m in ("framing", "overrun", "rx_full"))
    with link.Cart(fw_elf, syms, ["uart_st"]) as c:
        c.boot()
        c.step(4 * TICK)
        c.step(TICK, pokes=pokes16(framing, TOP) + pokes16(overrun, 0xFFF0) + pokes16(rx_full, 0x0020))
        st = c.status()
        assert (st.uart_frame_errors, st.uart_overruns) == (TOP, TOP)
        c.step(TICK, pokes=pokes16(overrun, 0x0123) + pokes16(rx_full, 0x0045))
        assert c.status().uart_overruns == 0x0168          # below the top: the plain sum


def test_deadline_misses_saturate(fw_elf, syms):
    """A tick that comes late (the interval since the previous one far from the
    period) is a deadline miss: counted, and faulted (DEADLINE).  At the top the count
    stays there."""
    misses, _ = syms["deadline_misses"]
    prev, _ = syms["tick_prev_entry"]
    with link.Cart(fw_elf, syms, ["tick_prev_entry"]) as c:
        c.boot()
        c.step(4 * TICK)
        assert c.status().deadline_misses == 0

        def late_tick(count_before):
            # the previous tick's entry moved half a timer period away: the next tick
            # measures an interval off by 32768 cycles, late by any tolerance
            at = c.step(TICK // 2)["tick_prev_entry"]
            extra = pokes16(misses, count_before) if count_before is not None else []
            c.step(TICK // 4, pokes=extra + pokes16(prev, (at + 0x8000) & 0xFFFF))
            c.step(2 * TICK)
            return c.status()

        st = late_tick(TOP - 1)
        assert st.deadline_misses == TOP and st.state == 5              # FAULT (DEADLINE)
        st = late_tick(None)
        assert st.deadline_misses == TOP


def test_reset_counters_saturate(fw_elf, syms, tmp_path):
    """The reset counters by cause live in the last 10 EEPROM bytes (0xFFFF there is
    erased = 0): they stop at 65534.  The .noinit count of resets since power-on stops
    at 65535."""
    image = bytearray(b"\xff" * 4096)
    struct.pack_into("<5H", image, 4096 - 10, 0xFFFD, 0, 0, 0xFFFE, 0)   # POR, EXT, BOR, WDT, JTAG
    ee = tmp_path / "eeprom.bin"
    ee.write_bytes(bytes(image))
    keep_addr, _ = syms["reset_keep"]
    lay = layouts.load(fw_elf)
    resets_at, crc_at = lay.member("reset_keep.resets")[0], lay.member("reset_keep.crc")[0]
    with link.Cart(fw_elf, syms, ["reset_keep"], eeprom=ee) as c:
        c.boot()
        c.step(20 * TICK)
        st = c.status()
        assert (st.resets["por"], st.resets["wdt"]) == (0xFFFE, 0xFFFE)
        # the .noinit count, with its record kept valid: stop the tick (no more stores),
        # then set the count to the top and the CRC to match, as reset.c computes it
        c.step(TICK, pokes=[(hc.io_register(fw_elf, "TCCR0"), 0)])
        c.step(TICK)
        k = bytearray(c.raw("reset_keep"))
        k[resets_at:resets_at + 2] = struct.pack("<H", TOP)
        crc = crc_ccitt(bytes(k[:crc_at]))
        c.watchdog_reset(then=pokes16(keep_addr + resets_at, TOP) + pokes16(keep_addr + crc_at, crc))
        s = c.boot()
        assert s["reset_keep"]["resets"] == TOP
        c.step(20 * TICK)
        st = c.status()
        assert (st.resets["por"], st.resets["wdt"]) == (0xFFFE, 0xFFFE)     # a WDT reset more: still the top
