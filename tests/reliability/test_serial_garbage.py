"""Issue 7.2 (CI size): corrupted and random frames on the serial line while the real
firmware balances the simulated cart (reliability/garbage.py says what is sent and
checked).  `make reliability` sends 10^4 items.

Finding (firmware, not fixed here): garbage that keeps long candidates open (a wrong
LEN, a frame cut short) at near the line rate starves the main loop - proto_poll()
reads bytes for as long as the ring has any, and the receiver rejects a candidate by
dropping one byte at a time with a memmove of the whole buffer (frame.c drop_first),
quadratic in the candidate length - so the watchdog resets the MCU.  At a quarter of
the line rate every check passes; at 20 bytes per ms the strict xfail below records the
failure and will report XPASS (a failure) once the firmware is fixed."""

import pytest

from reliability import garbage

WDRF = 0x08


def _failed(r):
    return [c for c in r.checks if not c[1]]


def test_garbage_at_a_quarter_of_the_line_rate_changes_nothing(hil_ready):
    r = garbage.run(600, seed=11, elf=hil_ready, bytes_per_step=5)
    assert r.bytes > 5000 and all(n > 50 for n in r.kinds.values()), (r.bytes, r.kinds)
    assert r.ok, _failed(r)
    assert r.status.crc_errors + r.status.frame_errors >= 300     # it saw the garbage


@pytest.mark.xfail(strict=True, raises=AssertionError, reason="watchdog reset: main loop starved by receiver "
                   "rescans of long bad candidates at near line rate (see module docstring)")
def test_garbage_at_near_line_rate_changes_nothing(hil_ready):
    r = garbage.run(400, seed=7, elf=hil_ready, kinds=("bad_len", "truncated"))
    if r.resets and r.reset_causes != [WDRF]:
        pytest.fail("resets other than the watchdog: %r" % r.reset_causes)   # not the known bug
    assert r.ok, _failed(r)
