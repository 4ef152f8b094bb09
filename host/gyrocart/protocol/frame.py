"""Frames of the gyrocart link: A5 5A LEN TYPE SEQ PAYLOAD CRC (docs/protocol.md).

The CRC is CRC-16/XMODEM (binascii.crc_hqx with initial value 0) over LEN, TYPE,
SEQ and PAYLOAD, sent little-endian.  The decoder follows the firmware's receiver
(firmware/logic/frame.c) rule for rule, counters included: a rejected candidate
loses only its first byte and everything after it is examined again, so a frame
hidden behind a false sync is still found.
"""

import binascii
from typing import List, NamedTuple

SYNC = b"\xa5\x5a"
FRAME_HEADER = 5
FRAME_OVERHEAD = 7
FRAME_MAX_PAYLOAD = 96
FRAME_MAX = FRAME_MAX_PAYLOAD + FRAME_OVERHEAD


def crc16(data, crc=0):
    """CRC-16/XMODEM of data, continuing from crc: crc16(b"123456789") == 0x31C3."""
    return binascii.crc_hqx(bytes(data), crc)


class Frame(NamedTuple):
    type: int
    seq: int
    payload: bytes


def encode_frame(type_, seq, payload=b""):
    """The bytes of one frame. Raises ValueError for a bad type, seq or payload length."""
    payload = bytes(payload)
    if not 0 <= type_ <= 0xFF or not 0 <= seq <= 0xFF:
        raise ValueError("frame type and seq are bytes: got type %r, seq %r" % (type_, seq))
    if len(payload) > FRAME_MAX_PAYLOAD:
        raise ValueError("payload of %d bytes is over the maximum of %d" % (len(payload), FRAME_MAX_PAYLOAD))
    body = bytes((len(payload), type_, seq)) + payload
    crc = crc16(body)
    return SYNC + body + bytes((crc & 0xFF, crc >> 8))


class FrameDecoder:
    """Streaming decoder: feed() any chunks, get the complete frames found so far.

    crc_errors and frame_errors count like the firmware's counters. Call idle() when
    the line has been quiet for a while (the firmware waits 50 ms) to give up on a
    truncated frame, so frames queued behind it come out.
    """

    def __init__(self):
        self._buf = bytearray()
        self.crc_errors = 0
        self.frame_errors = 0

    @property
    def pending(self):
        """Bytes held for an incomplete frame."""
        return len(self._buf)

    def feed(self, data) -> List[Frame]:
        self._buf += data
        return self._scan()

    def idle(self) -> List[Frame]:
        """Reject the incomplete candidate (a framing error if it had begun) and rescan."""
        if not self._buf:
            return []
        if len(self._buf) >= 2:     # "A5 5A" seen: a frame had started
            self.frame_errors += 1
        del self._buf[0]
        return self._scan()

    def flush(self) -> List[Frame]:
        """idle() until nothing is pending: everything an idle line would give."""
        out = []
        while self._buf:
            out += self.idle()
        return out

    def _scan(self):
        out = []
        buf = self._buf
        while buf:
            if buf[0] != SYNC[0]:
                at = buf.find(SYNC[0])
                del buf[:at if at >= 0 else len(buf)]
                continue
            if len(buf) < 2:
                break
            if buf[1] != SYNC[1]:
                del buf[0]
                continue
            if len(buf) < 3:
                break
            length = buf[2]
            if length > FRAME_MAX_PAYLOAD:
                self.frame_errors += 1
                del buf[0]
                continue
            total = length + FRAME_OVERHEAD
            if len(buf) < total:
                break
            end = FRAME_HEADER + length
            if crc16(buf[2:end]) != buf[end] | (buf[end + 1] << 8):
                self.crc_errors += 1
                del buf[0]
                continue
            out.append(Frame(buf[3], buf[4], bytes(buf[FRAME_HEADER:end])))
            del buf[:total]
        return out
