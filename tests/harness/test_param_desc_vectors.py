"""Known answers for the parameter self-description: every PARAM_DESC reply of the
real firmware (the avr-gcc ELF in the harness, its tables read from flash as on the
cart) must be byte-identical to tests/vectors/param_desc.txt, and so must the table
hash the IDENTITY reply carries (it versions the EEPROM record).

The vectors were recorded from the firmware whose flash held one 44-byte struct
param_desc per parameter; the compact table (shared unit strings, packed names,
16-bit limits) must describe every parameter exactly as that one did, including the
reply to an unknown id.  A change to the table itself (a new parameter, a new
default) changes the vectors on purpose: record them again from the firmware that
is known to describe the table correctly, and review the diff line by line."""

import link
from gyrocart.protocol import messages

from repo_paths import ROOT

VECTORS = ROOT / "tests" / "vectors" / "param_desc.txt"
UNKNOWN_IDS = (0xFE, 0xFF)


def expected():
    """(table hash, {id: reply payload}) from the vector file."""
    table_hash, replies = None, {}
    for line in VECTORS.read_text().splitlines():
        if not line or line.startswith("#"):
            continue
        key, value = line.split()
        if key == "hash":
            table_hash = int(value, 16)
        else:
            replies[int(key)] = bytes.fromhex(value)
    return table_hash, replies


def reply_payload(cart, pid):
    cart.ask(messages.param_desc, pid)
    raw = [f for f in cart.raw_frames if f.type == messages.MsgType.PARAM_DESC | 0x80]
    assert raw and raw[-1].seq == cart.seq
    return raw[-1].payload


def test_every_param_desc_reply_is_the_recorded_one(fw_elf, syms):
    table_hash, want = expected()
    with link.Cart(fw_elf, syms) as c:
        c.boot()
        ident = c.ask(messages.hello)
        count = c.ask(messages.param_desc, 0).count
        got = {pid: reply_payload(c, pid) for pid in list(range(count + 1)) + list(UNKNOWN_IDS)}
    assert ident.table_hash == table_hash, "table hash %04x, recorded %04x" % (ident.table_hash, table_hash)
    assert sorted(got) == sorted(want)
    bad = ["id %d: %s, recorded %s" % (pid, got[pid].hex(), want[pid].hex())
           for pid in sorted(want) if got[pid] != want[pid]]
    assert not bad, "\n".join(bad)
