"""The harness in-process (gyrocart.hil.inproc, hil/build/libgyrocart-hil.so): the same
replies as the gyrocart-hil program, bad requests end it with the program's message and
leave this process running, the EEPROM file is saved, instances are independent."""

import pytest

from gyrocart.hil import inproc
from gyrocart.hil.harness import Harness, HarnessError

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)


@pytest.fixture(scope="module")
def lib(hil_binary):
    if not inproc.available(hil_binary):
        pytest.skip("hil/build/libgyrocart-hil.so not built (make hil)")
    return inproc.library_path(hil_binary)


def request(k):
    """Step k of a run with encoder moves, UART bytes and ADC levels."""
    return dict(tilt=[(8000, k * 0.5), (16000, k * 0.5 + 0.4)], gimbal=[(16000, -k * 0.3)],
                wheel=[(16000, k * 1.7)], uart=[(100, 0x55)] if k % 50 == 7 else (),
                adc_mv=(k % 900, 100))


def reply(r):
    return (r.dead, r.cycle, r.resets, r.flags, r.pins, r.pwm_top, r.gimbal_high, r.wheel_high,
            tuple(r.uart), r.watch)


def test_same_replies_as_the_program(lib, hil_elf, hil_binary, tmp_path):
    watch = [(0x100, 16)]
    n = 300
    a = Harness(hil_elf, watch=watch, binary=hil_binary, eeprom=tmp_path / "a.bin")
    try:
        ra = [reply(a.step(16000, **request(k))) for k in range(n)]
    finally:
        a.close()
    # two instances at once, stepped in turn: each its own MCU
    b = inproc.InProcessHarness(hil_elf, watch=watch, binary=hil_binary, eeprom=tmp_path / "b.bin")
    c = inproc.InProcessHarness(hil_elf, watch=watch, binary=hil_binary)
    try:
        rb, rc = [], []
        for k in range(n):
            rb.append(reply(b.step(16000, **request(k))))
            if k % 2 == 0:
                rc.append(reply(c.step(16000, **request(k // 2))))
    finally:
        b.close()
        c.close()
    assert rb == ra and rc == ra[:len(rc)]
    assert any(r[8] for r in ra)                   # the firmware did talk
    # the EEPROM file is saved on close, as the program saves it on QUIT
    assert (tmp_path / "b.bin").read_bytes() == (tmp_path / "a.bin").read_bytes()


def test_bad_request_raises_with_the_programs_message(lib, hil_elf, hil_binary, tmp_path):
    h = inproc.InProcessHarness(hil_elf, binary=hil_binary, eeprom=tmp_path / "e.bin")
    h.step(16000)
    with pytest.raises(HarnessError, match="step of 0 cycles"):
        h.step(0)
    assert (tmp_path / "e.bin").stat().st_size == 4096        # saved when it stopped
    with pytest.raises(HarnessError):
        h.step(16000)                                           # it has ended
    h.close()
    with pytest.raises(HarnessError, match="bad number"):
        inproc.InProcessHarness(hil_elf, binary=hil_binary, extra=["--duty-sample", "x"])
    # and this process is still here, able to start a fresh one
    h2 = inproc.InProcessHarness(hil_elf, binary=hil_binary)
    assert h2.step(16000).cycle >= 16000
    h2.close()
