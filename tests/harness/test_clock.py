"""The firmware's clock and control rate as the host reads them from the firmware's headers
(gyrocart.hil.board.clock) are what the harness and the running firmware report."""

import hilclient as hc
import link
from gyrocart.hil import board
from gyrocart.protocol import messages


def test_clock_is_what_harness_and_firmware_report(fw_elf, syms):
    clk = board.clock()
    assert clk.tick * clk.control_hz == clk.f_cpu
    with hc.Hil(fw_elf) as h:
        assert h.f_cpu == clk.f_cpu
    with link.Cart(fw_elf, syms) as c:
        c.boot()
        ident = c.ask(messages.hello)
    assert (ident.f_cpu, ident.control_hz) == (clk.f_cpu, clk.control_hz)


def test_clock_reads_the_headers(tmp_path, monkeypatch):
    fw = tmp_path / "firmware"
    fw.mkdir()
    (fw / "board.h").write_text("#define BOARD_F_CPU_HZ      8000000UL  /* crystal */\n")
    (fw / "config.h").write_text("#define CONTROL_HZ          500u\n")
    monkeypatch.setattr(board, "firmware_dir", lambda: str(fw))
    board.clock.cache_clear()
    try:
        assert board.clock() == (8000000, 500, 16000)
    finally:
        board.clock.cache_clear()
