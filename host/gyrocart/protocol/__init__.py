"""The host side of the gyrocart serial protocol (docs/protocol.md).

    frame      CRC-16/XMODEM, frame encoding, a streaming decoder that resynchronizes
    msgdesc    the firmware's description of its messages (msg_table.h, from the ELF or the
               packaged copy) and the codecs built from it
    messages   message types, status codes, request builders, reply and telemetry parsers
    params     the parameters as the firmware describes them: the host's one model (Param,
               ParamTable), its exact scaling, the type and class codes
    schedule_table  the gain schedule's parameters and rule
    eeprom     the A/B parameter record in an EEPROM image (e.g. from `make eeprom-dump`)
    device     the device's side in Python (parse requests, encode replies), for fake devices

No serial-port code lives here: these functions turn messages into bytes and bytes
into messages, so the same code serves a real port, simavr and tests.
"""

from .frame import (FRAME_MAX, FRAME_MAX_PAYLOAD, FRAME_OVERHEAD, SYNC, Frame, FrameDecoder,
                    crc16, encode_frame)
from .messages import (PROTO_VERSION, Ack, ArmResult, Boot, ErrorReply, Identity, MsgType, ParamDesc,
                       ParamTable, ParamType, ParamValues, ProtocolError, Status, StatusReport,
                       StorageResult, TelemRate, Telemetry, parse_frame, parse_reply, request)

__all__ = [
    "FRAME_MAX", "FRAME_MAX_PAYLOAD", "FRAME_OVERHEAD", "SYNC", "Frame", "FrameDecoder",
    "crc16", "encode_frame", "PROTO_VERSION", "Ack", "ArmResult", "Boot", "ErrorReply", "Identity",
    "MsgType", "ParamDesc", "ParamTable", "ParamType", "ParamValues", "ProtocolError", "Status", "StatusReport", "StorageResult",
    "TelemRate", "Telemetry", "parse_frame", "parse_reply", "request",
]
