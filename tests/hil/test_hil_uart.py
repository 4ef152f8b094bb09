"""USART0 at 250000 baud: bytes injected by the harness are received by the RX interrupt
into the ring, and (the placeholder main loop echoes them) sent back by the TX interrupt."""

import fwstate
from fwstate import BOOT, TICK

BYTE_CYCLES = 11 * 64      # simavr's byte time at UBRR0 = 3 (16 MHz / 16 / 4 = 250 kBd)


def run_until_echoed(h, w, n_expected, max_steps=60):
    got, s = [], None
    for _ in range(max_steps):
        r = h.step(TICK)
        got += r.uart
        if len(got) >= n_expected:
            break
    s = w.decode(h.step(TICK))
    return got, s


def test_bytes_are_received_and_echoed(fw_elf, syms):
    msg = b"hello, gyrocart \x00\xff\x7f"
    h, w = fwstate.start(fw_elf, syms, ["uart_rx", "uart_st"])
    with h:
        h.step(BOOT)
        r = h.step(TICK, uart=[(100 + i, b) for i, b in enumerate(msg)])
        got = list(r.uart)
        more, s = run_until_echoed(h, w, len(msg) - len(got))
        got += more
        assert bytes(b for _, b in got) == msg
        # the RX ring's producer index counted every byte, all were consumed
        assert s["uart_rx"]["head"] == len(msg) and s["uart_rx"]["tail"] == len(msg)
        assert s["uart_st"] == {"framing": 0, "overrun": 0, "rx_full": 0}
        # injected at the line rate: byte i cannot be complete (and echoed) before its
        # start at 100 + i byte times plus its own byte time
        assert r.uart, "nothing echoed within the first step"
        for i, (offset, _) in enumerate(r.uart):
            assert offset >= 100 + (i + 1) * BYTE_CYCLES


def test_long_burst_is_paced_not_lost(fw_elf, syms):
    """300 bytes handed over at one cycle: more than simavr's 63-byte FIFO; the harness
    paces them at the line rate, the firmware loses none."""
    data = bytes((i * 37) & 0xFF for i in range(300))
    h, w = fwstate.start(fw_elf, syms, ["uart_rx", "uart_st"])
    with h:
        h.step(BOOT)
        r = h.step(TICK, uart=[(0, b) for b in data])
        got = list(r.uart)
        more, s = run_until_echoed(h, w, len(data) - len(got))
        got += more
        assert bytes(b for _, b in got) == data
        assert s["uart_st"] == {"framing": 0, "overrun": 0, "rx_full": 0}
        assert s["uart_rx"]["head"] == len(data) % 256
