"""Messages of the gyrocart link (docs/protocol.md): request builders, reply and
telemetry parsers, and the parameter descriptions the firmware sends about itself.

Builders return complete frames (bytes).  Parsers take a Frame (from FrameDecoder)
and return a dataclass, or raise ProtocolError when the payload does not have the
documented layout.  Values of parameters are "raw" integers (the firmware's
storage); the descriptions (ParamDesc) and their scaling are gyrocart.protocol.params.
"""

import enum
import struct
from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

from .. import exits
from ..errors import GyrocartError
from .frame import Frame, encode_frame
# the parameter descriptions and their wire codes: the one model, in params.py
from .params import (TYPE_RANGE, ParamClass, ParamDesc, ParamTable, ParamType,  # noqa: F401
                     raw_to_wire, wire_to_raw)

PROTO_VERSION = 2       # firmware/logic/proto.h: HELLO must say the same (Cart._handshake)
REPLY = 0x80
MAX_IDS = 31            # entries in one PARAM_GET / PARAM_SET
TELEM_MAX_HZ = 200
NO_INDEX = 0xFF
NO_SLOT = 0xFF
REQUEST_LAST = 0x3F     # requests 0x00..0x3F, replies 0x80..0xBF, unsolicited 0xC0..0xFF
UNSOLICITED = 0xC0


class ProtocolError(GyrocartError):
    """A frame from the device that does not follow docs/protocol.md."""

    exit_status = exits.PROTOCOL


class MsgType(enum.IntEnum):
    HELLO = 0x01
    STATUS = 0x02
    PARAM_DESC = 0x10
    PARAM_GET = 0x11
    PARAM_SET = 0x12
    PARAM_SAVE = 0x13
    PARAM_LOAD = 0x14
    PARAM_DEFAULTS = 0x15
    ARM = 0x20
    DISARM = 0x21
    CLEAR_FAULT = 0x22
    MOTOR_TEST = 0x23
    TELEM_RATE = 0x30
    TELEMETRY = 0xC0
    BOOT = 0xC1


class Status(enum.IntEnum):
    OK = 0
    E_UNKNOWN_TYPE = 1
    E_BAD_LENGTH = 2
    E_UNKNOWN_ID = 3
    E_RANGE = 4
    E_DUPLICATE_ID = 5
    E_BUSY = 6
    E_NO_RECORD = 7
    E_EEPROM = 8
    E_REFUSED = 9
    E_BAD_VALUE = 10
    E_LOCKED = 11           # PARAM_SET/LOAD/DEFAULTS: an IDLE-class parameter would change while BALANCING


def status_name(code):
    try:
        return Status(code).name
    except ValueError:
        return "status %d" % code


# STATUS boot_flags
BOOT_DEFAULTS = 0x01
BOOT_EE_BLANK = 0x02
BOOT_EE_CORRUPT = 0x04
BOOT_EE_OTHER = 0x08
# STATUS reset_cause (MCUCSR bits) and the order of the resets-by-cause counters
RESET_CAUSES = ("por", "ext", "bor", "wdt", "jtag")


# ---- requests ------------------------------------------------------------------

def request(type_, seq, payload=b""):
    """Any request frame (the builders below check their arguments first)."""
    if not 0 <= type_ <= REQUEST_LAST:
        raise ValueError("request types are 0x00..0x%02x, got %r" % (REQUEST_LAST, type_))
    return encode_frame(int(type_), seq, payload)


def hello(seq):
    return request(MsgType.HELLO, seq)


def status(seq):
    return request(MsgType.STATUS, seq)


def param_desc(seq, pid):
    return request(MsgType.PARAM_DESC, seq, bytes((_check_id(pid),)))


def param_get(seq, ids: Sequence[int]):
    ids = [_check_id(i) for i in ids]
    if not 1 <= len(ids) <= MAX_IDS:
        raise ValueError("PARAM_GET takes 1 to %d ids, got %d" % (MAX_IDS, len(ids)))
    return request(MsgType.PARAM_GET, seq, bytes(ids))


def param_set(seq, entries: Iterable[Tuple[int, int]]):
    """entries: (id, raw value) pairs, applied together or not at all."""
    payload = b"".join(struct.pack("<BH", _check_id(i), raw_to_wire(v)) for i, v in entries)
    if not 1 <= len(payload) // 3 <= MAX_IDS:
        raise ValueError("PARAM_SET takes 1 to %d entries, got %d" % (MAX_IDS, len(payload) // 3))
    return request(MsgType.PARAM_SET, seq, payload)


def param_save(seq):
    return request(MsgType.PARAM_SAVE, seq)


def param_load(seq):
    return request(MsgType.PARAM_LOAD, seq)


def param_defaults(seq):
    return request(MsgType.PARAM_DEFAULTS, seq)


def arm(seq):
    return request(MsgType.ARM, seq)


def disarm(seq):
    return request(MsgType.DISARM, seq)


def clear_fault(seq):
    return request(MsgType.CLEAR_FAULT, seq)


MOTOR_TEST_DUTY_MAX = 200      # firmware/logic/motortest.h MT_DUTY_MAX
MOTOR_TEST_MS_MAX = 1000       # MT_TICKS_MAX at 1000 ticks/s
# The gain schedule's rule, checked by the firmware at every PARAM_SET (E_BAD_VALUE):
# the used points' speeds rise by at least SCHED_MIN_SPAN_RPM, no gain steps by more
# than SCHED_MAX_GAIN_STEP raw between neighbours (firmware/logic/schedule.h).
SCHED_MIN_SPAN_RPM = 256       # SCHED_MIN_SPAN
SCHED_MAX_GAIN_STEP = 32767    # INT16_MAX, the SCHED_E_STEP bound


def motor_test(seq, duty, ms):
    """Pulse the gimbal motor at `duty` (law sense, i16) for `ms` ms; duty 0 stops.
    Any i16/u16 is encoded so that a test can see the firmware refuse a bad one."""
    if not -0x8000 <= duty <= 0x7FFF or not 0 <= ms <= 0xFFFF:
        raise ValueError("motor test duty %r / ms %r do not fit 16 bits" % (duty, ms))
    return request(MsgType.MOTOR_TEST, seq, struct.pack("<hH", duty, ms))


def telem_rate(seq, hz):
    """Start (1..200 Hz) or stop (0) telemetry.  Any u16 is encoded so that a test
    can see the firmware refuse a rate over 200."""
    if not 0 <= hz <= 0xFFFF:
        raise ValueError("telemetry rate %r does not fit 16 bits" % (hz,))
    return request(MsgType.TELEM_RATE, seq, struct.pack("<H", hz))


def _check_id(pid):
    if not 0 <= pid <= 0xFF:
        raise ValueError("parameter id %r is not a byte" % (pid,))
    return pid


# ---- replies ---------------------------------------------------------------------

@dataclass
class ErrorReply:
    """A status-only reply: the request itself was not understood."""
    request: int
    status: int


@dataclass
class Identity:
    status: int
    proto_version: int
    build_id: int
    f_cpu: int
    control_hz: int
    param_count: int
    table_hash: int
    max_payload: int
    telem_max_hz: int
    fw_version: str
    mcu: str


@dataclass
class StatusReport:
    status: int
    state: int
    fault: int
    reset_cause: int
    boot_flags: int
    uptime: int
    crc_errors: int
    frame_errors: int
    uart_frame_errors: int
    uart_overruns: int
    encoder_errors: int
    deadline_misses: int
    telem_dropped: int
    resets: Dict[str, int]
    stack_free: int
    ee_seq: int
    ee_slot: Optional[int]
    faults: int = 0         # every latched fault flag (fault is the lowest one as a code)
    tilt_ref: int = 0       # tilt reference: 0 none (index not seen), 1 index, 2 restored after a reset

    @property
    def booted_with_defaults(self):
        return bool(self.boot_flags & BOOT_DEFAULTS)


@dataclass
class ParamValues:
    """PARAM_GET and PARAM_SET replies: the values in force for the requested ids."""
    request: int
    status: int
    bad_index: Optional[int]
    values: List[Tuple[int, int]]       # (id, 16-bit wire value)

    def raw(self, descs: Sequence[ParamDesc]):
        """{id: raw value} with signs from the descriptions (descs[id])."""
        return {i: wire_to_raw(w, descs[i].type) for i, w in self.values if i < len(descs)}


@dataclass
class StorageResult:
    request: int
    status: int
    slot: Optional[int]
    seq: int


@dataclass
class Ack:
    request: int
    status: int


@dataclass
class ArmResult:
    request: int
    status: int
    reason: int
    state: int


@dataclass
class TelemRate:
    status: int
    period: int


@dataclass
class Telemetry:
    seq: int
    tick: int
    phi: int
    alpha: int
    phi_rate_q8: int
    alpha_rate_q8: int
    command: int
    wheel_rpm: int
    state: int
    faults: int
    cycles: int

    @property
    def phi_rate(self):
        """counts per tick"""
        return self.phi_rate_q8 / 256.0

    @property
    def alpha_rate(self):
        return self.alpha_rate_q8 / 256.0


@dataclass
class Boot:
    """Sent once after each start-up of the firmware."""
    proto_version: int
    boot_flags: int
    reset_cause: int
    ee_slot: Optional[int]
    ee_seq: int

    @property
    def booted_with_defaults(self):
        return bool(self.boot_flags & BOOT_DEFAULTS)


_IDENTITY = struct.Struct("<BBIIHBHBB")
_STATUS = struct.Struct("<BBBBBI" + "H" * 7 + "H" * 5 + "HHBHB")
_DESC = struct.Struct("<BBBBBHHHB")
_STORAGE = struct.Struct("<BBH")
_ARM = struct.Struct("<BBB")
_RATE = struct.Struct("<BH")
_TELEMETRY = struct.Struct("<HIhhhhhhBHH")
_BOOT = struct.Struct("<BBBBH")


def _strings(data, n, what):
    """Exactly n NUL-terminated ASCII strings filling data."""
    parts = bytes(data).split(b"\0")
    if len(parts) != n + 1 or parts[n] != b"":
        raise ProtocolError("%s: expected %d NUL-terminated strings in %r" % (what, n, bytes(data)))
    try:
        return [p.decode("ascii") for p in parts[:n]]
    except UnicodeDecodeError:
        raise ProtocolError("%s: strings are not ASCII: %r" % (what, bytes(data))) from None


def _fixed(st, payload, what):
    if len(payload) != st.size:
        raise ProtocolError("%s: payload of %d bytes, expected %d" % (what, len(payload), st.size))
    return st.unpack(payload)


def parse_frame(frame: Frame):
    """Any frame from the device: a reply dataclass, Telemetry or Boot."""
    t, p = frame.type, frame.payload
    if t == MsgType.TELEMETRY:
        return Telemetry(*_fixed(_TELEMETRY, p, "TELEMETRY"))
    if t == MsgType.BOOT:
        ver, flags, cause, slot, seq = _fixed(_BOOT, p, "BOOT")
        return Boot(ver, flags, cause, None if slot == NO_SLOT else slot, seq)
    if t >= UNSOLICITED:
        raise ProtocolError("unknown unsolicited frame type 0x%02x" % t)
    return parse_reply(frame)


def parse_reply(frame: Frame):
    t, p = frame.type, frame.payload
    req = t & ~REPLY
    try:
        name = MsgType(req).name
    except ValueError:
        name = "0x%02x" % req
    if not REPLY <= t < UNSOLICITED:
        raise ProtocolError("frame type 0x%02x is not a reply" % t)
    if not p:
        raise ProtocolError("reply to %s without a status byte" % name)
    if p[0] in (Status.E_UNKNOWN_TYPE, Status.E_BAD_LENGTH):
        if len(p) != 1:
            raise ProtocolError("%s reply with %s carries %d extra bytes" % (name, status_name(p[0]), len(p) - 1))
        return ErrorReply(req, p[0])
    if req == MsgType.HELLO:
        if len(p) < _IDENTITY.size:
            raise ProtocolError("identity reply of %d bytes is too short" % len(p))
        fields = _IDENTITY.unpack_from(p)
        version, mcu = _strings(p[_IDENTITY.size:], 2, "identity")
        return Identity(*fields, fw_version=version, mcu=mcu)
    if req == MsgType.STATUS:
        f = _fixed(_STATUS, p, "STATUS")
        return StatusReport(*f[:13], resets=dict(zip(RESET_CAUSES, f[13:18])), stack_free=f[18],
                            ee_seq=f[19], ee_slot=None if f[20] == NO_SLOT else f[20],
                            faults=f[21], tilt_ref=f[22])
    if req == MsgType.PARAM_DESC:
        if len(p) < _DESC.size:
            raise ProtocolError("PARAM_DESC reply of %d bytes is too short" % len(p))
        st, pid, count, ptype, q, mn, mx, df, cls = _DESC.unpack_from(p)
        pname, unit = _strings(p[_DESC.size:], 2, "PARAM_DESC")
        if st == Status.OK:
            try:
                ptype = ParamType(ptype)
            except ValueError:
                raise ProtocolError("parameter %d has unknown type %d" % (pid, ptype)) from None
            try:
                cls = ParamClass(cls)
            except ValueError:
                raise ProtocolError("parameter %d has unknown class %d" % (pid, cls)) from None
            mn, mx, df = (wire_to_raw(v, ptype) for v in (mn, mx, df))
        return ParamDesc(st, pid, count, ptype, q, mn, mx, df, pname, unit, cls)
    if req in (MsgType.PARAM_GET, MsgType.PARAM_SET):
        if len(p) < 2 or (len(p) - 2) % 3:
            raise ProtocolError("%s reply of %d bytes is not 2 + 3n" % (name, len(p)))
        vals = [struct.unpack_from("<BH", p, 2 + 3 * k) for k in range((len(p) - 2) // 3)]
        return ParamValues(req, p[0], None if p[1] == NO_INDEX else p[1], vals)
    if req in (MsgType.PARAM_SAVE, MsgType.PARAM_LOAD):
        st, slot, seq = _fixed(_STORAGE, p, name)
        return StorageResult(req, st, None if slot == NO_SLOT else slot, seq)
    if req == MsgType.PARAM_DEFAULTS:
        _fixed(struct.Struct("<B"), p, name)
        return Ack(req, p[0])
    if req in (MsgType.ARM, MsgType.DISARM, MsgType.CLEAR_FAULT, MsgType.MOTOR_TEST):
        return ArmResult(req, *_fixed(_ARM, p, name))
    if req == MsgType.TELEM_RATE:
        return TelemRate(*_fixed(_RATE, p, name))
    raise ProtocolError("reply to unknown request %s" % name)
