"""USART0 at 250000 baud with the real firmware: protocol requests (gyrocart.protocol)
injected by the harness at the line rate are received by the RX interrupt into the
ring, the main loop's dispatcher answers, and the TX interrupt sends the replies.
Bytes in and out are checked: what arrived (the ring's producer index, the driver's
error counters), when it could arrive, and that the replies leave paced by the line."""

import fwstate
import hilclient as hc
import link
from fwstate import TICK
from gyrocart.protocol import messages

BYTE_CYCLES = 11 * 64      # simavr's byte time at UBRR0 = 3 (16 MHz / 16 / 4 = 250 kBd)
NAMES = ["uart_rx", "uart_st"]


def test_requests_are_received_and_answered(fw_elf, syms):
    with link.Cart(fw_elf, syms, NAMES) as c:
        c.boot()
        c.step(4 * TICK)                       # the BOOT frame goes out first
        assert [type(f) for f in c.frames] == [messages.Boot]
        head0 = c.state["uart_rx"]["head"]

        ident = c.ask(messages.hello)
        assert isinstance(ident, messages.Identity)
        assert (ident.status, ident.proto_version, ident.f_cpu, ident.control_hz, ident.mcu) == \
            (0, messages.PROTO_VERSION, 16000000, 1000, "atmega128")
        st = c.status()
        assert st.status == 0 and st.reset_cause & 0x01          # power-on in the harness
        ids = list(range(min(ident.param_count, messages.MAX_IDS)))
        vals = c.ask(messages.param_get, ids)
        assert vals.status == 0 and [i for i, _ in vals.values] == ids
        # each parameter's value is its default after a boot from a blank EEPROM
        tab = link.table(c)
        assert st.booted_with_defaults
        assert vals.raw(tab.params) == {i: tab[i].default for i in ids}

        c.step(2 * TICK)
        sent = 7 + 7 + (7 + len(ids)) + sum(7 + 1 for _ in range(len(tab)))
        # every byte went through the RX ring and was consumed; the driver lost none
        assert c.state["uart_rx"]["head"] == (head0 + sent) % 256
        assert c.state["uart_rx"]["tail"] == c.state["uart_rx"]["head"]
        assert c.state["uart_st"] == {"framing": 0, "overrun": 0, "rx_full": 0}
        st = c.status()
        assert (st.uart_frame_errors, st.uart_overruns, st.crc_errors, st.frame_errors) == (0, 0, 0, 0)


def test_reply_cannot_precede_its_request_and_leaves_at_the_line_rate(fw_elf, syms):
    with link.Cart(fw_elf, syms, NAMES) as c:
        c.boot()
        c.step(8 * TICK)                       # BOOT frame sent, line idle
        start = c.cycle
        n_out = len(c.out)
        req = messages.status(7)
        c.step(TICK, uart=[(100, b) for b in req])
        for _ in range(10):
            c.step(TICK)
        out = c.out[n_out:]
        frames = c.frames[1:]
        assert len(frames) == 1 and isinstance(frames[0], messages.StatusReport)
        assert len(out) == 7 + 41                                # one STATUS reply, nothing else
        # the request's last byte is complete at 100 + 7 byte times at the earliest
        assert out[0][0] - start >= 100 + len(req) * BYTE_CYCLES
        # the TX interrupt feeds UDR0 as the line empties (UDR0 double-buffers the
        # shift register): byte k+1 can be written once byte k starts shifting, so
        # never before t_1 + (k-1) byte times (a few cycles of simavr's rounding
        # allowed); and the reply is not held up: the line stays busy to its end
        t = [o for o, _ in out]
        assert all(t[k] - t[0] >= (k - 1) * BYTE_CYCLES - 8 for k in range(2, len(t)))
        assert t[-1] - t[0] <= (len(t) - 1) * BYTE_CYCLES + 400


def test_long_burst_is_paced_not_lost(fw_elf, syms):
    """A 400-byte burst handed over at one cycle - more than simavr's 63-byte FIFO and
    the firmware's 64-byte ring: the harness paces it at the line rate and the firmware
    must take every byte.  The burst is what a receiver has to digest without answering
    (line noise without sync bytes, and frames with a bad CRC), then a HELLO; the bad
    CRCs are counted exactly and the HELLO answered."""
    noise = bytes((i * 37 + 11) & 0x7F for i in range(200))          # no 0xA5 in it
    bad = []
    for k in range(20):
        f = bytearray(messages.param_get(k, [k % 5]))
        f[-1] ^= 0x40                                                # CRC broken
        bad += f
    hello = messages.hello(99)
    burst = noise + bytes(bad) + hello
    assert len(burst) > 300
    with link.Cart(fw_elf, syms, NAMES) as c:
        c.boot()
        c.step(4 * TICK)
        head0 = c.state["uart_rx"]["head"]
        c.send(burst)
        c.until(lambda c: any(isinstance(f, messages.Identity) for f in c.frames),
                2 * len(burst) * BYTE_CYCLES // TICK + 20)
        assert c.state["uart_rx"]["head"] == (head0 + len(burst)) % 256
        assert c.state["uart_st"] == {"framing": 0, "overrun": 0, "rx_full": 0}
        st = c.status()
        assert (st.crc_errors, st.frame_errors, st.uart_overruns) == (20, 0, 0)


def test_rxd0_has_its_pull_up(fw_elf, syms):
    """RXD0 (PE0) is also the ISP's PDI: with the serial adapter unplugged nothing drives
    it, so the firmware keeps its pull-up on (PORTE0 = 1, DDRE0 = 0: the receiver overrides
    the direction, the pull-up stays under PORTE0's control)."""
    porte, ddre = hc.io_register(fw_elf, "PORTE"), hc.io_register(fw_elf, "DDRE")
    h = hc.Hil(fw_elf, watch=[(porte, 1), (ddre, 1)])
    with h:
        r = h.step(fwstate.BOOT)
    assert r.watch[0][0] & 0x01 and not r.watch[1][0] & 0x01
