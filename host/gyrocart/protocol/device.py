"""The device's side of the messages, in Python: parse requests, encode replies and
unsolicited frames, with the firmware's rules (docs/protocol.md).

For fake devices in host-side tests and simulations; the firmware itself is C
(firmware/logic/proto.c).  encode_reply(parse_frame(f), f.seq) gives back the
frame f byte for byte (tests/gyrocart/protocol/test_protocol_cross.py checks it on frames the
C dispatcher sent).
"""

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

from .frame import encode_frame
from . import messages as m


@dataclass
class Request:
    type: int
    seq: int
    status: int                                   # OK, E_UNKNOWN_TYPE or E_BAD_LENGTH
    fields: Dict[str, int] = field(default_factory=dict)    # the request layout's fixed fields
    entries: List[Tuple[int, ...]] = field(default_factory=list)    # its entries (PARAM_SET: (id, wire value))

    @property
    def ids(self):
        """PARAM_DESC's id or PARAM_GET's ids."""
        return [e[0] for e in self.entries] if self.entries else [self.fields["id"]] if "id" in self.fields else []

    @property
    def rate_hz(self):
        return self.fields.get("rate_hz")

    @property
    def motor(self):
        """MOTOR_TEST: (duty, ms)."""
        return (self.fields["duty"], self.fields["ms"]) if "duty" in self.fields else None


def parse_request(frame) -> Optional[Request]:
    """A request as the firmware sees it, or None for a frame it ignores (TYPE >= 0x40):
    its type and length rule from the firmware's description."""
    t, p = frame.type, frame.payload
    if t > m.REQUEST_LAST:
        return None
    req = Request(t, frame.seq, m.Status.OK)
    msg = m.DESC.by_type.get(t)
    if msg is None or msg.request is None:
        req.status = m.Status.E_UNKNOWN_TYPE
    elif not msg.length_ok(len(p)):
        req.status = m.Status.E_BAD_LENGTH
    else:
        v = msg.request.unpack(p, msg.name)
        req.entries = v.pop("entries", [])
        req.fields = v
    return req


def encode_reply(msg, seq):
    """The frame for a reply dataclass (from messages), Telemetry or Boot."""
    if isinstance(msg, m.ErrorReply):
        return encode_frame(msg.request | m.REPLY, seq, bytes((msg.status,)))
    if isinstance(msg, m.ParamDesc):
        req, layout = m.MsgType.PARAM_DESC, m.DESC["PARAM_DESC"].reply
        values = dict(status=msg.status, id=msg.id, count=msg.count, type=msg.type, q=msg.q,
                      min=m.raw_to_wire(msg.min), max=m.raw_to_wire(msg.max), name=msg.name, unit=msg.unit,
                      cls=int(msg.cls), **{"def": m.raw_to_wire(msg.default)})
    elif isinstance(msg, m.ParamValues):
        req, layout = msg.request, m.DESC["PARAM_GET"].reply
        values = dict(status=msg.status, bad_index=m.NO_INDEX if msg.bad_index is None else msg.bad_index,
                      entries=msg.values)
    elif isinstance(msg, m.CaptureData):
        req, layout = msg.request, m.DESC["CAPTURE_READ"].reply
        values = dict(status=msg.status, first=msg.first, entries=[(v,) for v in msg.values])
    elif isinstance(msg, tuple(m.RECORDS.values())):
        layout = msg.layout
        values = m.record_values(msg)
        first = next(x for x in m.DESC.messages.values() if x.reply is layout)
        if first.request is None:               # unsolicited; telemetry numbers its frames itself
            return encode_frame(first.type, msg.seq & 0xFF if isinstance(msg, m.Telemetry) else seq,
                                layout.pack(values))
        req = getattr(msg, "request", first.type)
    else:
        raise TypeError("not a message: %r" % (msg,))
    return encode_frame(req | m.REPLY, seq, layout.pack(values))
