"""The few protocol frames the HIL sends and reads itself (docs/protocol.md, version 1).

Only what a scenario needs at simulated times: HELLO, STATUS, PARAM_SET, ARM,
DISARM, CLEAR_FAULT, TELEM_RATE out; every reply and TELEMETRY in.  The host
tool's codec (gyrocart.protocol) is the full implementation for real ports;
this one exists because the lockstep channel has no wall-clock timeouts.
"""

import binascii
import struct
from collections import namedtuple

SYNC = b"\xA5\x5A"
MAX_PAYLOAD = 96

HELLO, STATUS, PARAM_SET, ARM, DISARM, CLEAR_FAULT, TELEM_RATE = 0x01, 0x02, 0x12, 0x20, 0x21, 0x22, 0x30
TELEMETRY = 0xC0
SEND_TYPES = {"hello": HELLO, "status": STATUS, "arm": ARM, "disarm": DISARM, "clear_fault": CLEAR_FAULT}
STATES = ("INIT", "SPINUP", "READY", "BALANCING", "FALLEN", "FAULT")   # supervisor.h enum sup_state

Frame = namedtuple("Frame", "type seq payload")
Telemetry = namedtuple("Telemetry", "seq tick phi alpha phi_rate alpha_rate command wheel_rpm state faults cycles")
_TELEM = struct.Struct("<HIhhhhhhBHH")


def encode(mtype, seq, payload=b""):
    if len(payload) > MAX_PAYLOAD:
        raise ValueError("payload of %d bytes (at most %d)" % (len(payload), MAX_PAYLOAD))
    body = bytes((len(payload), mtype, seq & 0xFF)) + payload
    return SYNC + body + binascii.crc_hqx(body, 0).to_bytes(2, "little")


def param_set_payload(assigns):
    """assigns: [(Param, raw)] -> PARAM_SET payload."""
    from .fwparams import raw_bytes
    return b"".join(bytes((p.id,)) + raw_bytes(p, v) for p, v in assigns)


def telem_rate_payload(hz):
    return int(hz).to_bytes(2, "little")


def parse_telemetry(payload):
    if len(payload) < _TELEM.size:
        return None
    return Telemetry(*_TELEM.unpack_from(payload))


class Receiver:
    """Resynchronizing frame parser: feed bytes, collect frames (the protocol's rules)."""

    def __init__(self):
        self.buf = bytearray()
        self.crc_errors = 0

    def feed(self, data):
        self.buf += data
        out = []
        b = self.buf
        while True:
            i = b.find(SYNC)
            if i < 0:
                del b[:max(0, len(b) - 1)]
                return out
            del b[:i]
            if len(b) < 5:
                return out
            n = b[2]
            if n > MAX_PAYLOAD:
                del b[:1]
                continue
            if len(b) < n + 7:
                return out
            body = bytes(b[2:5 + n])
            crc = int.from_bytes(b[5 + n:7 + n], "little")
            if binascii.crc_hqx(body, 0) != crc:
                self.crc_errors += 1
                del b[:1]
                continue
            out.append(Frame(body[1], body[2], body[3:]))
            del b[:n + 7]
