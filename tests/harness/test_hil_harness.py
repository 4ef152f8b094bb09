"""The harness itself: exact step boundaries, determinism, clear errors on bad input,
free-run mode."""

import struct
import subprocess

import fwstate
import hilclient as hc
from fwstate import BOOT, TICK
from repo_paths import make


def scenario(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, ["enc_tilt", "enc_gimbal", "timing", "tick_in"])
    out = []
    with h:
        fwstate.boot(h, w, outs=out, tilt=[(0, 3.5)])
        for i in range(30):
            out.append(h.step(TICK, tilt=[(TICK // 3, 3.5 + i), (TICK, 3.5 + 2 * i)],
                              gimbal=[(TICK, -1.7 * i)], wheel=[(TICK, 5.3 * i)],
                              uart=[(50, 0x30 + i)], adc_mv=(10 * i, 4000 - 10 * i),
                              levels=i & 3))
    return out


def test_same_inputs_same_outputs(fw_elf, syms):
    a = scenario(fw_elf, syms)
    b = scenario(fw_elf, syms)
    assert a == b
    assert any(r.uart for r in a)          # the scenario does exercise the outputs


def test_steps_end_at_their_cycle_without_drift(fw_elf, syms):
    h, w = fwstate.start(fw_elf, syms, [])
    with h:
        nominal = 0
        for n in [BOOT, 1, 7, 999, TICK, 3 * TICK + 5, 123457]:
            r = h.step(n)
            nominal += n
            # a step ends after the instruction (or interrupt entry) that reaches its end
            assert nominal <= r.cycle <= nominal + 5


def raw_run(hil_bin, fw_elf, payload):
    return subprocess.run([hil_bin, str(fw_elf)], input=payload, capture_output=True, timeout=30)


def test_bad_requests_get_a_clear_error(fw_elf, hil_bin):
    hdr = hc.STEP_HDR
    cases = {
        b"XXXX" + bytes(hdr.size - 4): b"bad request magic",
        hdr.pack(b"STEP", 0, 0, 0, 3, 0, 0, 0, 0, 0): b"step of 0 cycles",
        hdr.pack(b"STEP", 100, 0, 0, 3, 2, 0, 0, 0, 0) + hc.SAMPLE.pack(50, 1.0) + hc.SAMPLE.pack(40, 2.0):
            b"out of order",
        hdr.pack(b"STEP", 100, 0, 0, 3, 1, 0, 0, 0, 0) + hc.SAMPLE.pack(101, 1.0): b"beyond the step",
        hdr.pack(b"STEP", 100, 0, 0, 3, 1, 0, 0, 0, 0) + hc.SAMPLE.pack(10, float("nan")): b"not a finite",
        hdr.pack(b"STEP", 100, 0, 0, 3, 0, 0, 0, 0, 1) + hc.POKE.pack(0x10, 1): b"outside I/O and SRAM",
        hdr.pack(b"STEP", 100, 0, 0, 3, 1, 0, 0, 0, 0): b"end of input",
    }
    for payload, message in cases.items():
        p = raw_run(hil_bin, fw_elf, payload)
        assert p.returncode == 2 and message in p.stderr, (payload, p.stderr)
        # nothing but the hello went out: no half-applied step was reported
        assert len(p.stdout) == hc.HELLO.size


def test_quit_and_end_of_input_are_clean(fw_elf, hil_bin):
    for payload in (b"", hc.STEP_HDR.pack(b"QUIT", 0, 0, 0, 0, 0, 0, 0, 0, 0)):
        p = raw_run(hil_bin, fw_elf, payload)
        assert p.returncode == 0
        magic, version, f_cpu, watch_len, _ = hc.HELLO.unpack(p.stdout)
        assert (magic, version, f_cpu, watch_len) == (b"GCH1", hc.PROTO_VERSION, 16000000, 0)


def test_free_run_reports_its_speed(fw_elf, hil_bin):
    p = subprocess.run([hil_bin, "--free-run", "0.2", str(fw_elf)], capture_output=True, timeout=60)
    assert p.returncode == 0 and p.stdout == b""
    line = [l for l in p.stderr.decode().splitlines() if l.startswith("free-run:")]
    assert line and "0.200 simulated s" in line[0] and "Timer1 TOP 799" in line[0]


def test_harness_refuses_a_board_h_that_does_not_match_the_chip(fw_elf, tmp_path):
    """Build the harness against a board.h whose TILT_B is on a pin that is not INT5's:
    it must stop at start-up with a message naming the signal."""
    import os
    board = open(os.path.join(fwstate.hilclient.ROOT, "firmware", "board.h")).read()
    bad = board.replace("#define PIN_TILT_B          E, 5", "#define PIN_TILT_B          E, 3")
    assert bad != board, "board.h changed: update this test's replacement"
    (tmp_path / "board.h").write_text(bad)
    make("hil-variant", BOARD_DIR=tmp_path)        # hil/hil.mk: the harness's own flags
    exe = tmp_path / "gyrocart-hil"
    p = subprocess.run([str(exe), str(fw_elf)], input=b"", capture_output=True, timeout=30)
    assert p.returncode == 2 and b"TILT_B is on PE3 but INT5 is not on that pin" in p.stderr
