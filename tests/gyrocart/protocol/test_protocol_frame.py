"""The Python frame codec: shared vectors, resynchronization after garbage,
truncated, oversized and corrupted frames (the same cases as tests/firmware/unit/test_frame.c)."""

import random

import pytest
from hypothesis import given, settings, strategies as st

from repo_paths import ROOT
from gyrocart.protocol import FRAME_MAX, FRAME_MAX_PAYLOAD, Frame, FrameDecoder, crc16, encode_frame

VECTORS = ROOT / "tests" / "vectors"


def vector_lines(name):
    for line in (VECTORS / name).read_text().splitlines():
        if line and not line.startswith("#"):
            yield line.split()


def unhex(s):
    return b"" if s == "-" else bytes.fromhex(s)


def test_crc_vectors():
    rows = list(vector_lines("crc16.txt"))
    assert len(rows) >= 8
    for data, want in rows:
        assert crc16(unhex(data)) == int(want, 16), data
    assert crc16(b"123456789") == 0x31C3
    # continuing from a running value gives the same as one pass
    assert crc16(b"6789", crc16(b"12345")) == 0x31C3


def test_frame_vectors():
    rows = list(vector_lines("frames.txt"))
    assert len(rows) >= 6
    for t, s, payload, frame in rows:
        t, s, payload, frame = int(t, 16), int(s, 16), unhex(payload), unhex(frame)
        assert encode_frame(t, s, payload) == frame
        assert FrameDecoder().feed(frame) == [Frame(t, s, payload)]


def test_encode_limits():
    assert len(encode_frame(1, 2, bytes(FRAME_MAX_PAYLOAD))) == FRAME_MAX
    with pytest.raises(ValueError):
        encode_frame(1, 2, bytes(FRAME_MAX_PAYLOAD + 1))
    with pytest.raises(ValueError):
        encode_frame(256, 0)
    with pytest.raises(ValueError):
        encode_frame(1, -1)


def random_frames(rng, n):
    return [Frame(rng.randrange(256), rng.randrange(256),
                  bytes(rng.randrange(256) for _ in range(rng.randrange(FRAME_MAX_PAYLOAD + 1))))
            for _ in range(n)]


def garbage(rng, n):
    return bytes(rng.choice((0xA5, 0x5A, rng.randrange(256))) for _ in range(n))


def test_garbage_between_frames():
    rng = random.Random(1)
    frames = random_frames(rng, 300)
    stream = b"".join(garbage(rng, rng.randrange(300)) + encode_frame(*f) for f in frames)
    d = FrameDecoder()
    got = d.feed(stream) + d.flush()
    assert got == frames
    assert d.crc_errors > 0 and d.frame_errors > 0
    assert d.pending == 0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.binary(max_size=120), st.integers(0, 255), st.binary(max_size=FRAME_MAX_PAYLOAD)),
                max_size=8),
       st.integers(1, 40))
def test_chunking_does_not_matter(parts, chunk):
    """Any garbage, any frames, fed whole or in chunks: every frame comes out, in order."""
    stream = b"".join(g + encode_frame(0x11, s, p) for g, s, p in parts)
    whole = FrameDecoder()
    a = whole.feed(stream) + whole.flush()
    pieces = FrameDecoder()
    b = []
    for i in range(0, len(stream), chunk):
        b += pieces.feed(stream[i:i + chunk])
    b += pieces.flush()
    assert a == b
    assert (whole.crc_errors, whole.frame_errors) == (pieces.crc_errors, pieces.frame_errors)
    wanted = [Frame(0x11, s, p) for _, s, p in parts]
    # each sent frame is found; garbage may by chance hold extra valid frames
    it = iter(a)
    assert all(any(f == g for g in it) for f in wanted)


def test_truncated_then_good():
    rng = random.Random(2)
    f = encode_frame(0x12, 1, bytes(rng.randrange(256) for _ in range(40)))
    good = Frame(0x34, 2, b"hello")
    for cut in range(1, len(f)):
        d = FrameDecoder()
        got = d.feed(f[:cut] + encode_frame(*good)) + d.flush()
        assert got == [good], cut
    # without an idle gap, more traffic pushes the good frames out
    d = FrameDecoder()
    got = d.feed(f[:10] + encode_frame(*good) * 10)
    assert got == [good] * 10 and d.crc_errors == 1


def test_oversized_length():
    good = Frame(1, 9, b"")
    for length in range(FRAME_MAX_PAYLOAD + 1, 256):
        d = FrameDecoder()
        assert d.feed(bytes((0xA5, 0x5A, length, 0x12, 0)) + encode_frame(*good)) == [good]
        assert d.frame_errors == 1


def test_single_bit_errors_rejected():
    f = encode_frame(0x11, 3, bytes(range(20)))
    good = Frame(0x22, 4, b"abc")
    for bit in range(16, len(f) * 8):
        bad = bytearray(f)
        bad[bit // 8] ^= 1 << (bit % 8)
        d = FrameDecoder()
        assert d.feed(bytes(bad) + encode_frame(*good)) + d.flush() == [good], bit
