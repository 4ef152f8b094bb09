"""Messages of the gyrocart link (docs/protocol.md): request builders, reply and
telemetry parsers, and the parameter descriptions the firmware sends about itself.

Builders return complete frames (bytes).  Parsers take a Frame (from FrameDecoder)
and return a dataclass, or raise ProtocolError when the payload does not have its
layout.  The type codes, the layouts and the length rules are the firmware's own
description (msgdesc, from firmware/logic/msg_table.h); the reply records are made
from those layouts, so a field added to a message there appears here by itself.
Values of parameters are "raw" integers (the firmware's storage); the descriptions
(ParamDesc) and their scaling are gyrocart.protocol.params.
"""

import dataclasses
import enum
import struct
from dataclasses import dataclass
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

from .. import exits
from ..errors import GyrocartError
from . import msgdesc
from .frame import Frame, encode_frame
# the parameter descriptions and their wire codes: the one model, in params.py
from .params import (TYPE_RANGE, ParamClass, ParamDesc, ParamTable, ParamType,  # noqa: F401
                     raw_to_wire, wire_to_raw)

DESC = msgdesc.packaged()

PROTO_VERSION = DESC.version    # firmware/logic/msg_table.h: HELLO must say the same (Cart._handshake)
REPLY = 0x80
MAX_IDS = DESC["PARAM_SET"].nmax    # entries in one PARAM_GET / PARAM_SET
TELEM_MAX_HZ = 200
NO_INDEX = 0xFF
NO_SLOT = 0xFF
REQUEST_LAST = 0x3F     # requests 0x00..0x3F, replies 0x80..0xBF, unsolicited 0xC0..0xFF
UNSOLICITED = 0xC0


class ProtocolError(GyrocartError):
    """A frame from the device that does not follow docs/protocol.md."""

    exit_status = exits.PROTOCOL


# The type codes, as the firmware's table names them (HELLO, STATUS, ..., TELEMETRY, BOOT).
MsgType = enum.IntEnum("MsgType", [(m.name, m.type) for m in DESC.messages.values()])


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


def _payload(name, **fields):
    """A request's payload, built from its layout in the firmware's description."""
    return DESC[name].request.pack(fields)


def hello(seq):
    return request(MsgType.HELLO, seq)


def status(seq):
    return request(MsgType.STATUS, seq)


def param_desc(seq, pid):
    return request(MsgType.PARAM_DESC, seq, _payload("PARAM_DESC", id=_check_id(pid)))


def param_get(seq, ids: Sequence[int]):
    ids = [_check_id(i) for i in ids]
    if not 1 <= len(ids) <= MAX_IDS:
        raise ValueError("PARAM_GET takes 1 to %d ids, got %d" % (MAX_IDS, len(ids)))
    return request(MsgType.PARAM_GET, seq, _payload("PARAM_GET", entries=[(i,) for i in ids]))


def param_set(seq, entries: Iterable[Tuple[int, int]]):
    """entries: (id, raw value) pairs, applied together or not at all."""
    entries = [(_check_id(i), raw_to_wire(v)) for i, v in entries]
    if not 1 <= len(entries) <= MAX_IDS:
        raise ValueError("PARAM_SET takes 1 to %d entries, got %d" % (MAX_IDS, len(entries)))
    return request(MsgType.PARAM_SET, seq, _payload("PARAM_SET", entries=entries))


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
    return request(MsgType.MOTOR_TEST, seq, _payload("MOTOR_TEST", duty=duty, ms=ms))


def telem_rate(seq, hz):
    """Start (1..200 Hz) or stop (0) telemetry.  Any u16 is encoded so that a test
    can see the firmware refuse a rate over 200."""
    if not 0 <= hz <= 0xFFFF:
        raise ValueError("telemetry rate %r does not fit 16 bits" % (hz,))
    return request(MsgType.TELEM_RATE, seq, _payload("TELEM_RATE", rate_hz=hz))


# The channels a capture can record, in mask bit order (firmware/logic/msg_table.h,
# capture_record): the mask's bit k is CAPTURE_CHANNELS[k].
CAPTURE_CHANNELS = tuple(f.name for f in DESC.layouts["capture_record"].fields)
CAPTURE_IDLE, CAPTURE_RUNNING, CAPTURE_DONE = 0, 1, 2


def capture(seq, mask, decimate, records):
    """Start (mask != 0) or stop (mask 0) a capture; any u8/u8/u16 is encoded so that
    a test can see the firmware refuse a bad one."""
    if not (0 <= mask <= 0xFF and 0 <= decimate <= 0xFF and 0 <= records <= 0xFFFF):
        raise ValueError("capture mask %r / decimate %r / records %r do not fit their fields"
                         % (mask, decimate, records))
    return request(MsgType.CAPTURE, seq, _payload("CAPTURE", mask=mask, decimate=decimate,
                                                   records=records))


def capture_status(seq):
    return request(MsgType.CAPTURE_STATUS, seq)


def capture_read(seq, first):
    """Up to 46 captured values from index `first` on."""
    if not 0 <= first <= 0xFFFF:
        raise ValueError("capture index %r does not fit 16 bits" % (first,))
    return request(MsgType.CAPTURE_READ, seq, _payload("CAPTURE_READ", first=first))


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
class ParamValues:
    """PARAM_GET and PARAM_SET replies: the values in force for the requested ids."""
    request: int
    status: int
    bad_index: Optional[int]
    values: List[Tuple[int, int]]       # (id, 16-bit wire value)

    def raw(self, descs: Sequence[ParamDesc]):
        """{id: raw value} with signs from the descriptions (descs[id])."""
        return {i: wire_to_raw(w, descs[i].type) for i, w in self.values if i < len(descs)}


# ---- records made from the reply layouts --------------------------------------------
# What the host adds to a layout: which fields say "none" with 0xFF, which arrays are
# keyed, which records carry the request they answer (a layout several requests share,
# and PARAM_DEFAULTS's ack), and the properties below.
_NONE_IF_FF = ("ee_slot", "slot", "bad_index")
_KEYED = {"resets": RESET_CAUSES}


class _BootFlags:
    @property
    def booted_with_defaults(self):
        return bool(self.boot_flags & BOOT_DEFAULTS)


class _Rates:
    @property
    def phi_rate(self):
        """counts per tick"""
        return self.phi_rate_q8 / 256.0

    @property
    def alpha_rate(self):
        return self.alpha_rate_q8 / 256.0


def _record(cls_name, layout, doc, with_request=False, bases=()):
    """A dataclass with a field per field of the layout, in wire order."""
    lay = DESC.layouts[layout]
    fields = [("request", int)] if with_request else []
    for f in lay.fields + lay.strings:
        ftype = str if f.type == "STR" else Dict[str, int] if f.name in _KEYED else \
            Optional[int] if f.name in _NONE_IF_FF else int
        fields.append((f.name, ftype))
    cls = dataclasses.make_dataclass(cls_name, fields, bases=bases,
                                     namespace={"__doc__": doc, "__module__": __name__})
    cls.layout = lay
    return cls


Identity = _record("Identity", "identity", "HELLO reply: what the firmware image is.")
StatusReport = _record("StatusReport", "status", "STATUS reply: state and counters.", bases=(_BootFlags,))
StorageResult = _record("StorageResult", "storage", "PARAM_SAVE / PARAM_LOAD reply.", with_request=True)
Ack = _record("Ack", "ack", "A status-only reply (PARAM_DEFAULTS).", with_request=True)
ArmResult = _record("ArmResult", "arm_result", "ARM, DISARM, CLEAR_FAULT, MOTOR_TEST reply.", with_request=True)
TelemRate = _record("TelemRate", "telem_rate", "TELEM_RATE reply.")
Telemetry = _record("Telemetry", "telemetry", "One control tick's snapshot, unsolicited.", bases=(_Rates,))
Boot = _record("Boot", "boot", "Sent once after each start-up of the firmware.", bases=(_BootFlags,))
CaptureStatus = _record("CaptureStatus", "capture_status", "CAPTURE, CAPTURE_STATUS reply.",
                        with_request=True)
RECORDS = {c.layout.name: c for c in (Identity, StatusReport, StorageResult, Ack, ArmResult, TelemRate,
                                       Telemetry, Boot, CaptureStatus)}


@dataclass
class CaptureData:
    """CAPTURE_READ reply: the captured i16 values from index `first` on."""
    request: int
    status: int
    first: int
    values: List[int]


def _decode(cls, values, req):
    kw = {"request": req} if "request" in cls.__dataclass_fields__ else {}
    for name, v in values.items():
        if name in _NONE_IF_FF:
            v = None if v == NO_SLOT else v
        elif name in _KEYED:
            v = dict(zip(_KEYED[name], v))
        kw[name] = v
    return cls(**kw)


def record_values(msg):
    """{field: wire value} of a record (the inverse of its decoding), for encoders."""
    out = {}
    for f in msg.layout.fields + msg.layout.strings:
        v = getattr(msg, f.name)
        if f.name in _NONE_IF_FF:
            v = NO_SLOT if v is None else v
        elif f.name in _KEYED:
            v = tuple(v[k] for k in _KEYED[f.name])
        out[f.name] = v
    return out


def _unpack(layout, payload, what):
    try:
        return layout.unpack(payload, what)
    except msgdesc.PayloadError as exc:
        raise ProtocolError(str(exc)) from None


def parse_frame(frame: Frame):
    """Any frame from the device: a reply dataclass, Telemetry or Boot."""
    t, p = frame.type, frame.payload
    m = DESC.by_type.get(t) if t >= UNSOLICITED else None
    if m is not None and m.request is None:
        return _decode(RECORDS[m.reply.name], _unpack(m.reply, p, m.name), None)
    if t >= UNSOLICITED:
        raise ProtocolError("unknown unsolicited frame type 0x%02x" % t)
    return parse_reply(frame)


def parse_reply(frame: Frame):
    t, p = frame.type, frame.payload
    req = t & ~REPLY
    m = DESC.by_type.get(req)
    name = m.name if m is not None else "0x%02x" % req
    if not REPLY <= t < UNSOLICITED:
        raise ProtocolError("frame type 0x%02x is not a reply" % t)
    if not p:
        raise ProtocolError("reply to %s without a status byte" % name)
    if p[0] in (Status.E_UNKNOWN_TYPE, Status.E_BAD_LENGTH):
        if len(p) != 1:
            raise ProtocolError("%s reply with %s carries %d extra bytes" % (name, status_name(p[0]), len(p) - 1))
        return ErrorReply(req, p[0])
    if m is None or m.request is None:
        raise ProtocolError("reply to unknown request %s" % name)
    v = _unpack(m.reply, p, "%s reply" % name)
    if m.reply.name == "param_desc":
        return _param_desc(v)
    if m.reply.name == "capture_data":
        return CaptureData(req, v["status"], v["first"], [e[0] for e in v["entries"]])
    if m.reply.name == "values":
        return ParamValues(req, v["status"], None if v["bad_index"] == NO_INDEX else v["bad_index"], v["entries"])
    return _decode(RECORDS[m.reply.name], v, req)


def _param_desc(v):
    st, pid, ptype, cls = v["status"], v["id"], v["type"], v["cls"]
    mn, mx, df = v["min"], v["max"], v["def"]
    if st == Status.OK:
        try:
            ptype = ParamType(ptype)
        except ValueError:
            raise ProtocolError("parameter %d has unknown type %d" % (pid, ptype)) from None
        try:
            cls = ParamClass(cls)
        except ValueError:
            raise ProtocolError("parameter %d has unknown class %d" % (pid, cls)) from None
        mn, mx, df = (wire_to_raw(x, ptype) for x in (mn, mx, df))
    return ParamDesc(st, pid, v["count"], ptype, v["q"], mn, mx, df, v["name"], v["unit"], cls)
