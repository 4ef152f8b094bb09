"""TelemetryStream.samples(since_tick=...): frames of an earlier stream still in flight
are dropped before counting, so a reading counts `ticks` of cart time from `since_tick`
(bring-up readings came back empty when a stale frame started the count)."""

from types import SimpleNamespace

from gyrocart.device.stream import TelemetryStream


class FakeCart:
    timeout = 0.2

    def __init__(self, batches):
        self.batches = list(batches)

    def _telemetry_frames(self, wait):
        return self.batches.pop(0) if self.batches else []

    def identity(self):
        return SimpleNamespace(control_hz=1000)


def frames(ticks, seq0=0):
    return [SimpleNamespace(tick=t, seq=(seq0 + i) & 0xFF, alpha=t) for i, t in enumerate(ticks)]


def stream(batches):
    s = TelemetryStream(FakeCart(batches), 100)
    s.period = 10
    return s


def test_stale_frame_would_end_the_count_at_once_without_since():
    s = stream([frames([1000]), frames(range(5000, 5200, 10), 1)])
    got = [x.tick for x in s.samples(ticks=100)]
    assert got == [1000]          # the stale frame started the count: nothing from now


def test_since_tick_drops_the_stale_frame_and_counts_from_the_first_new_one():
    s = stream([frames([1000]), frames(range(5000, 5200, 10), 1)])
    got = [x.tick for x in s.samples(ticks=100, since_tick=4990)]
    assert got == list(range(5000, 5100, 10))


def test_a_new_stream_does_not_start_with_an_earlier_streams_frames():
    """A stream's last frames arrive before the TELEM_RATE 0 reply and are kept by the
    cart while it waits for replies (in its backlog, or not yet looked at after a
    reply); the next stream drops them when it starts, so its first sample is one of
    its own (an ARM between two streams was followed by a sample from before it: state
    INIT, and a bring-up test gave up on the spin-up).  The cart's own request() and
    telemetry code run here; only the serial line is a stand-in that answers the new
    stream's TELEM_RATE with one more stale frame, the reply, then two new frames."""
    import collections
    import struct

    from gyrocart.device.client import Cart
    from gyrocart.protocol import FrameDecoder, MsgType, encode_frame

    def telem(tick):
        p = bytearray(23)
        p[2:6] = tick.to_bytes(4, "little")          # seq u16, then tick u32
        return encode_frame(MsgType.TELEMETRY, tick & 0xFF, bytes(p))

    class Line:
        def __init__(self):
            self.incoming = b""

        def write(self, frame):
            (f,) = FrameDecoder().feed(frame)
            assert f.type == MsgType.TELEM_RATE
            reply = encode_frame(MsgType.TELEM_RATE | 0x80, f.seq, struct.pack("<BH", 0, 5))
            self.incoming += telem(1980) + reply + telem(2400) + telem(2405)

        def read(self, wait):
            data, self.incoming = self.incoming, b""
            return data

    cart = Cart.__new__(Cart)
    cart.link, cart.timeout, cart.retries = Line(), 0.2, 0
    cart.progress = lambda text: None
    cart._seq, cart._rx, cart._bytes_in, cart._connected = 0, FrameDecoder(), 0, True
    cart.telemetry_tick_before_reply = None
    stale = FrameDecoder().feed(telem(1978) + telem(1979))
    cart._backlog = collections.deque(stale[:1])          # kept while waiting for a reply
    cart._unread = stale[1:]                              # after a reply, not looked at yet
    with TelemetryStream(cart, 200) as s:
        assert s.period == 5
        got = [t.tick for t in cart._telemetry_frames(0.0)]
    assert got == [2400, 2405]
