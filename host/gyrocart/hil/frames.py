"""The protocol frames the HIL sends and reads at simulated times, through the host
codec gyrocart.protocol (docs/protocol.md): this module only names what the runner
uses, so the wire format lives in one place.
"""

from ..device.names import STATES as _STATE_NAMES
from ..protocol import FRAME_MAX, Frame, FrameDecoder, MsgType, ProtocolError, parse_frame, request

HELLO, STATUS = MsgType.HELLO, MsgType.STATUS
PARAM_GET, PARAM_SET = MsgType.PARAM_GET, MsgType.PARAM_SET
PARAM_SAVE, PARAM_LOAD, PARAM_DEFAULTS = MsgType.PARAM_SAVE, MsgType.PARAM_LOAD, MsgType.PARAM_DEFAULTS
ARM, DISARM, CLEAR_FAULT, TELEM_RATE = MsgType.ARM, MsgType.DISARM, MsgType.CLEAR_FAULT, MsgType.TELEM_RATE
TELEMETRY, BOOT = MsgType.TELEMETRY, MsgType.BOOT
SEND_TYPES = {"hello": HELLO, "status": STATUS, "arm": ARM, "disarm": DISARM, "clear_fault": CLEAR_FAULT,
              "save": PARAM_SAVE, "load": PARAM_LOAD, "defaults": PARAM_DEFAULTS}
# enum sup_state by value, from the host's one table of the supervisor's names
STATES = tuple(_STATE_NAMES[i] for i in range(len(_STATE_NAMES)))
REPLY = 0x80
ARM_RESULTS = (ARM | REPLY, DISARM | REPLY, CLEAR_FAULT | REPLY, MsgType.MOTOR_TEST | REPLY)

Receiver = FrameDecoder


def encode(mtype, seq, payload=b""):
    return request(mtype, seq & 0xFF, payload)


def param_set_payload(assigns):
    """assigns: [(fwparams.Param, raw)] -> PARAM_SET payload."""
    from .fwparams import raw_bytes
    return b"".join(bytes((p.id,)) + raw_bytes(p, v) for p, v in assigns)


def telem_rate_payload(hz):
    return int(hz).to_bytes(2, "little")


def reply_state(fr):
    """The controller state a reply reports (STATUS, or an arm result), else None."""
    p = fr.payload
    if fr.type == STATUS | REPLY and len(p) >= 2 and p[0] == 0:
        return p[1]
    if fr.type in ARM_RESULTS and len(p) == 3:
        return p[2]
    return None


def parse_telemetry(payload):
    """gyrocart.protocol.Telemetry (seq, tick, phi, alpha, ..., state, faults), or None."""
    try:
        return parse_frame(Frame(TELEMETRY, 0, bytes(payload)))
    except ProtocolError:
        return None
