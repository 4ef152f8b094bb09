"""The device's side of the messages, in Python: parse requests, encode replies and
unsolicited frames, with the firmware's rules (docs/protocol.md).

For fake devices in host-side tests and simulations; the firmware itself is C
(firmware/logic/proto.c).  encode_reply(parse_frame(f), f.seq) gives back the
frame f byte for byte (tests/gyrocart/protocol/test_protocol_cross.py checks it on frames the
C dispatcher sent).
"""

import struct
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

from .frame import encode_frame
from . import messages as m

_NO_PAYLOAD = (m.MsgType.HELLO, m.MsgType.STATUS, m.MsgType.PARAM_SAVE, m.MsgType.PARAM_LOAD,
               m.MsgType.PARAM_DEFAULTS, m.MsgType.ARM, m.MsgType.DISARM, m.MsgType.CLEAR_FAULT)


@dataclass
class Request:
    type: int
    seq: int
    status: int                                   # OK, E_UNKNOWN_TYPE or E_BAD_LENGTH
    ids: List[int] = field(default_factory=list)  # PARAM_DESC (one), PARAM_GET
    entries: List[Tuple[int, int]] = field(default_factory=list)   # PARAM_SET: (id, wire value)
    rate_hz: Optional[int] = None                 # TELEM_RATE
    motor: Optional[Tuple[int, int]] = None       # MOTOR_TEST: (duty, ms)


def parse_request(frame) -> Optional[Request]:
    """A request as the firmware sees it, or None for a frame it ignores (TYPE >= 0x40)."""
    t, p = frame.type, frame.payload
    if t > m.REQUEST_LAST:
        return None
    req = Request(t, frame.seq, m.Status.OK)
    n = len(p)
    if t in _NO_PAYLOAD:
        ok = n == 0
    elif t == m.MsgType.PARAM_DESC:
        ok = n == 1
        req.ids = list(p)
    elif t == m.MsgType.PARAM_GET:
        ok = 1 <= n <= m.MAX_IDS
        req.ids = list(p)
    elif t == m.MsgType.PARAM_SET:
        ok = n and n % 3 == 0 and n // 3 <= m.MAX_IDS
        if ok:
            req.entries = [struct.unpack_from("<BH", p, 3 * k) for k in range(n // 3)]
    elif t == m.MsgType.TELEM_RATE:
        ok = n == 2
        if ok:
            (req.rate_hz,) = struct.unpack("<H", p)
    elif t == m.MsgType.MOTOR_TEST:
        ok = n == 4
        if ok:
            req.motor = struct.unpack("<hH", p)
    else:
        req.status = m.Status.E_UNKNOWN_TYPE
        return req
    if not ok:
        req.status = m.Status.E_BAD_LENGTH
    return req


def _cstr(s):
    return s.encode("ascii") + b"\0"


def _slot(slot):
    return m.NO_SLOT if slot is None else slot


def encode_reply(msg, seq):
    """The frame for a reply dataclass (from messages), Telemetry or Boot."""
    if isinstance(msg, m.Telemetry):
        return encode_frame(m.MsgType.TELEMETRY, msg.seq & 0xFF, m._TELEMETRY.pack(
            msg.seq, msg.tick, msg.phi, msg.alpha, msg.phi_rate_q8, msg.alpha_rate_q8, msg.command,
            msg.wheel_rpm, msg.state, msg.faults, msg.cycles))
    if isinstance(msg, m.Boot):
        return encode_frame(m.MsgType.BOOT, seq, m._BOOT.pack(msg.proto_version, msg.boot_flags,
                                                               msg.reset_cause, _slot(msg.ee_slot), msg.ee_seq))
    if isinstance(msg, m.ErrorReply):
        return encode_frame(msg.request | m.REPLY, seq, bytes((msg.status,)))
    if isinstance(msg, m.Identity):
        req = m.MsgType.HELLO
        payload = m._IDENTITY.pack(msg.status, msg.proto_version, msg.build_id, msg.f_cpu, msg.control_hz,
                                   msg.param_count, msg.table_hash, msg.max_payload, msg.telem_max_hz) + \
            _cstr(msg.fw_version) + _cstr(msg.mcu)
    elif isinstance(msg, m.StatusReport):
        req = m.MsgType.STATUS
        payload = m._STATUS.pack(msg.status, msg.state, msg.fault, msg.reset_cause, msg.boot_flags, msg.uptime,
                                 msg.crc_errors, msg.frame_errors, msg.uart_frame_errors, msg.uart_overruns,
                                 msg.encoder_errors, msg.deadline_misses, msg.telem_dropped,
                                 *(msg.resets[c] for c in m.RESET_CAUSES), msg.stack_free, msg.ee_seq,
                                 _slot(msg.ee_slot), msg.faults, msg.tilt_ref)
    elif isinstance(msg, m.ParamDesc):
        req = m.MsgType.PARAM_DESC
        payload = m._DESC.pack(msg.status, msg.id, msg.count, msg.type, msg.q, m.raw_to_wire(msg.min),
                               m.raw_to_wire(msg.max), m.raw_to_wire(msg.default), int(msg.cls)) + \
            _cstr(msg.name) + _cstr(msg.unit)
    elif isinstance(msg, m.ParamValues):
        req = msg.request
        payload = bytes((msg.status, m.NO_INDEX if msg.bad_index is None else msg.bad_index)) + \
            b"".join(struct.pack("<BH", i, w) for i, w in msg.values)
    elif isinstance(msg, m.StorageResult):
        req = msg.request
        payload = m._STORAGE.pack(msg.status, _slot(msg.slot), msg.seq)
    elif isinstance(msg, m.Ack):
        req = msg.request
        payload = bytes((msg.status,))
    elif isinstance(msg, m.ArmResult):
        req = msg.request
        payload = m._ARM.pack(msg.status, msg.reason, msg.state)
    elif isinstance(msg, m.TelemRate):
        req = m.MsgType.TELEM_RATE
        payload = m._RATE.pack(msg.status, msg.period)
    else:
        raise TypeError("not a message: %r" % (msg,))
    return encode_frame(req | m.REPLY, seq, payload)
