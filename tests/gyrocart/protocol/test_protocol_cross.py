"""Cross-language checks: the C firmware modules (host build) and the Python codec
talk to each other.

- The same random streams, and a stream ending in a frame cut at each of its bytes, go
  through the C receiver (build/host/unit/test_frame --decode) and the Python FrameDecoder:
  the same frames and the same error counters.
- A session of Python-built requests drives the real C dispatcher
  (build/host/unit/test_proto --device, with fake drivers) and the Python parsers read
  its replies, telemetry and EEPROM image; the parameter descriptions it sends are
  compared with firmware/logic/param_table.h, read here independently.
"""

import random
import re
import subprocess

import pytest

from repo_paths import HOST_UNIT, ROOT
from gyrocart.protocol import FrameDecoder, MsgType, ParamTable, ParamType, Status, encode_frame, parse_frame
from gyrocart.protocol import device, eeprom
from gyrocart.protocol import messages as m


def exe(name):
    path = HOST_UNIT / name
    if not path.exists():
        pytest.fail("%s was not built: run the tests through `make test`" % path)
    return str(path)


def c_decode(stream):
    out = subprocess.run([exe("test_frame"), "--decode"], input=stream, capture_output=True, check=True,
                         timeout=60).stdout.decode()
    frames, counters = [], None
    for line in out.splitlines():
        f = line.split()
        if f[0] == "frame":
            frames.append((int(f[1], 16), int(f[2], 16), b"" if f[3] == "-" else bytes.fromhex(f[3])))
        elif f[0] == "counters":
            counters = (int(f[1]), int(f[2]))
    return frames, counters


@pytest.mark.parametrize("seed", range(4))
def test_receivers_agree(seed):
    rng = random.Random(seed)
    parts = []
    for _ in range(150):
        parts.append(bytes(rng.choice((0xA5, 0x5A, rng.randrange(256))) for _ in range(rng.randrange(120))))
        frame = encode_frame(rng.randrange(256), rng.randrange(256),
                             bytes(rng.randrange(256) for _ in range(rng.randrange(97))))
        if rng.random() < 0.2:          # truncated
            frame = frame[:rng.randrange(1, len(frame))]
        parts.append(frame)
    py = agree(b"".join(parts))
    assert len(py) > 100


def agree(stream):
    """Both receivers on `stream`, then an idle line: the same frames, the same counters."""
    d = FrameDecoder()
    py = [tuple(f) for f in d.feed(stream) + d.flush()]
    c, counters = c_decode(stream)
    assert py == c
    assert counters == (d.crc_errors, d.frame_errors)
    return py


# A payload with a sync inside: once the cut frame is given up, its rest holds another
# candidate, itself cut short.
CUT = encode_frame(0x21, 7, b"\x01\x02\xa5\x5a\x04\x05\x06\x07\x08\x09")


@pytest.mark.parametrize("tail", range(len(CUT) + 1))
def test_receivers_agree_on_a_stream_ending_in_a_cut_frame(tail):
    """Every place a frame can be cut, as the line goes quiet: nothing, the first sync
    byte, right after A5 5A (a framing error for both), inside LEN/TYPE/SEQ, payload
    and CRC, and the whole frame."""
    whole = encode_frame(0x10, 1, b"ok")
    py = agree(whole + CUT[:tail])
    assert py[0] == (0x10, 1, b"ok") and len(py) == (2 if tail == len(CUT) else 1)


def table_from_header():
    """param_table.h's entries, parsed from the source text."""
    text = (ROOT / "firmware" / "logic" / "param_table.h").read_text()
    units = dict(re.findall(r'U\(\s*(\w+),\s*"([^"]*)"\s*\)', text))
    rows = re.findall(r'X\(\s*(\w+),\s*"([^"]*)",\s*PT_(\w+),\s*(\w+),\s*(-?\d+),\s*(-?\d+),\s*(-?\d+),\s*(-?\d+),\s*(LIVE|IDLE)\s*\)',
                      text)
    assert rows and units, "no entries parsed from param_table.h"
    return [dict(name=r[1], type=ParamType[r[2]], unit=units[r[3]], min=int(r[4]), max=int(r[5]), default=int(r[6]),
                 q=int(r[7]), cls=m.ParamClass[r[8]]) for r in rows]


def run_device(requests, ticks, tmp_path):
    image = tmp_path / "eeprom.bin"
    out = subprocess.run([exe("test_proto"), "--device", str(ticks), str(image)], input=b"".join(requests),
                         capture_output=True, check=True, timeout=60).stdout
    d = FrameDecoder()
    frames = d.feed(out)
    assert d.pending == 0 and d.crc_errors == 0 and d.frame_errors == 0
    for f in frames:                    # the Python device-side encoders rebuild every frame exactly
        assert device.encode_reply(parse_frame(f), f.seq) == encode_frame(*f)
    boot = parse_frame(frames[0])       # the first frame after start-up, from a blank EEPROM
    assert isinstance(boot, m.Boot) and boot.booted_with_defaults and boot.boot_flags & m.BOOT_EE_BLANK
    frames = frames[1:]
    return [parse_frame(f) for f in frames], frames, image.read_bytes()


def test_session_against_c_dispatcher(tmp_path):
    header = table_from_header()
    n = len(header)
    reqs = [m.hello(0)] + [m.param_desc(1 + i, i) for i in range(n)]
    parsed, frames, _ = run_device(reqs, 200, tmp_path)
    ident = parsed[0]
    assert isinstance(ident, m.Identity) and ident.proto_version == m.PROTO_VERSION
    assert (ident.param_count, ident.f_cpu, ident.control_hz, ident.max_payload) == (n, 16000000, 1000, 96)
    assert ident.mcu == "atmega128" and frames[0].seq == 0
    table = ParamTable.from_descs(parsed[1:])
    for d, h in zip(table.params, header):
        assert (d.name, d.type, d.unit, d.min, d.max, d.default, d.q, d.cls) == \
            (h["name"], h["type"], h["unit"], h["min"], h["max"], h["default"], h["q"], h["cls"])

    # a second session: set two parameters, one rejected set, get, save, telemetry, status
    first, last = table[0], table[n - 1]
    new_first = first.max if first.default != first.max else first.min
    new_last = last.max if last.default != last.max else last.min
    bad = next((d for d in table.params if d.max < {ParamType.U8: 255, ParamType.U16: 65535,
                                                     ParamType.I16: 32767}[d.type]), None)
    # the rejected set: a value just over a maximum, or an unknown id if no range allows that
    bad_entry, bad_status = ((bad.id, bad.max + 1), Status.E_RANGE) if bad else ((n, 0), Status.E_UNKNOWN_ID)
    reqs = [m.hello(0),
            m.param_set(1, [(first.id, new_first), (last.id, new_last)]),
            m.param_set(2, [(first.id, first.default), bad_entry]),
            m.param_get(3, [first.id, last.id]),
            m.param_save(4),
            m.telem_rate(5, 200),
            m.status(6)]
    parsed, frames, image = run_device(reqs, 1000, tmp_path)
    replies = {f.seq: p for f, p in zip(frames, parsed) if f.type != MsgType.TELEMETRY}
    telem = [p for f, p in zip(frames, parsed) if f.type == MsgType.TELEMETRY]
    ok = replies[1]
    assert ok.status == Status.OK and ok.raw(table.params) == {first.id: new_first, last.id: new_last}
    rejected = replies[2]
    assert rejected.status == bad_status and rejected.bad_index == 1
    assert rejected.raw(table.params)[first.id] == new_first        # the values still in force
    assert replies[3].raw(table.params) == {first.id: new_first, last.id: new_last}
    assert replies[4] == m.StorageResult(MsgType.PARAM_SAVE, Status.OK, 0, 1)
    assert replies[5] == m.TelemRate(Status.OK, 5)
    st = replies[6]
    assert st.booted_with_defaults and st.boot_flags & m.BOOT_EE_BLANK and st.crc_errors == 0
    # telemetry at 200 Hz: consecutive seq, 5 ticks apart, fields as the fake fills them
    assert len(telem) > 100
    assert all(b.seq == (a.seq + 1) & 0xFFFF and b.tick - a.tick == 5 for a, b in zip(telem, telem[1:]))
    assert all(t.phi == ((t.tick * 3 - 500 + 0x8000) & 0xFFFF) - 0x8000 and t.phi_rate == 1.0 and
               t.command == -799 and t.cycles == 1234 for t in telem)
    # the EEPROM image the C side wrote, read by the Python record parser
    slot = eeprom.newest(image, n, ident.table_hash, table.params)
    assert slot is not None and (slot.slot, slot.seq) == (0, 1)
    raw = [m.wire_to_raw(w, d.type) for w, d in zip(slot.words, table.params)]
    want = [d.default for d in table.params]
    want[first.id], want[last.id] = new_first, new_last
    assert raw == want


@pytest.mark.parametrize("seed", range(3))
def test_garbage_session_against_c_dispatcher(tmp_path, seed):
    """Requests buried in noise (two thirds of it sync bytes) are answered in order:
    exactly the requests a receiver finds in the stream.  Noise can, with odds of
    2**-16 per false start, form a valid frame that swallows real ones (it happens
    with seed 0); the device then ignores it (TYPE >= 0x40) or answers it, as the
    decoder predicts."""
    rng = random.Random(seed + 5)
    reqs = []
    for k in range(30):
        reqs.append(bytes(rng.choice((0xA5, 0x5A, rng.randrange(256))) for _ in range(rng.randrange(60))))
        reqs.append(m.status(k))
    d = FrameDecoder()
    found = d.feed(b"".join(reqs)) + d.flush()
    expected = [f.seq for f in found if f.type <= m.REQUEST_LAST]
    assert len(expected) >= 27
    parsed, frames, _ = run_device(reqs, 3000, tmp_path)
    assert [f.seq for f in frames] == expected
    assert all(isinstance(p, (m.StatusReport, m.ErrorReply)) for p in parsed)


def test_documented_version_is_the_one_both_sides_speak():
    """docs/protocol.md names the version in its title, HELLO and BOOT; the C
    dispatcher's HELLO says the host's PROTO_VERSION (test above)."""
    doc = (ROOT / "docs" / "protocol.md").read_text()
    title = re.match(r"# gyrocart serial protocol \(version (\d+)\)", doc)
    rows = re.findall(r"^\| \d+\s*\| 1\s*\| proto_version \| (\d+) \(this document\) \|$", doc, re.M)
    assert title and int(title.group(1)) == m.PROTO_VERSION
    assert len(rows) == 2 and all(int(v) == m.PROTO_VERSION for v in rows), rows
