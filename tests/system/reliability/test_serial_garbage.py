"""Serial garbage (CI size): corrupted and random frames on the serial line while the real
firmware balances the simulated cart (reliability/garbage.py says what is sent and
checked).  `make reliability` sends 10^4 items.

Found by this check and fixed: garbage that keeps long candidates open (a wrong LEN, a
frame cut short) at near the line rate starved the main loop - proto_poll() read bytes
for as long as the ring had any, and the receiver rejected a candidate by dropping one
byte at a time with a memmove of the whole buffer, quadratic in the candidate length -
so the watchdog reset the MCU (255 resets, the cart fell).  Now a rejection skips to
the next sync byte in one move (frame.c drop_first) and proto_poll() examines at most
PROTO_RX_BUDGET bytes per call; the test at 20 bytes per ms guards it."""

from reliability import garbage

def _failed(r):
    return [c for c in r.checks if not c[1]]


def test_garbage_at_a_quarter_of_the_line_rate_changes_nothing(hil_ready):
    r = garbage.run(600, seed=11, elf=hil_ready, bytes_per_step=5)
    assert r.bytes > 5000 and all(n > 50 for n in r.kinds.values()), (r.bytes, r.kinds)
    assert r.ok, _failed(r)
    assert r.status.crc_errors + r.status.frame_errors >= 300     # it saw the garbage


def test_garbage_at_near_line_rate_changes_nothing(hil_ready):
    r = garbage.run(400, seed=7, elf=hil_ready, kinds=("bad_len", "truncated"))
    assert not r.resets, "MCU resets during the flood, causes %r" % r.reset_causes
    assert r.ok, _failed(r)
