"""The firmware's parameter record in an EEPROM image (docs/protocol.md, "EEPROM record").

Two slots, A at 0x010 and B at 0x090; the newest valid one is in force.  Use it on an
image read with `make eeprom-dump` (Intel hex: convert to bytes first) or from simavr.
"""

import enum
import struct
from dataclasses import dataclass
from typing import List, Optional

from .frame import crc16

SLOT_BASE = 0x010
SLOT_STRIDE = 0x080
FORMAT = 1
COMMIT = 0x5A


class SlotState(enum.Enum):
    VALID = "valid"
    BLANK = "blank"
    OTHER = "other"       # well-formed record of another table, count or format
    CORRUPT = "corrupt"


@dataclass
class Slot:
    slot: int
    state: SlotState
    seq: Optional[int] = None
    table_hash: Optional[int] = None
    words: Optional[List[int]] = None     # 16-bit stored values, in id order


def record_len(count):
    return 7 + 2 * count + 2


def read_slot(image, slot, count, table_hash, descs=None):
    """What slot 0 (A) or 1 (B) of image holds for a firmware with count parameters and
    table_hash.  With descs (ParamDesc list), values outside their range make it corrupt,
    as in the firmware."""
    base = SLOT_BASE + slot * SLOT_STRIDE
    n = record_len(count)
    rec = bytes(image[base:base + n])
    if len(rec) < n:
        raise ValueError("EEPROM image of %d bytes is too short for slot %d" % (len(image), slot))
    if rec == b"\xff" * n:
        return Slot(slot, SlotState.BLANK)
    if rec[0] != COMMIT:
        return Slot(slot, SlotState.CORRUPT)
    if crc16(rec[1:n - 2]) != rec[n - 2] | (rec[n - 1] << 8):
        return Slot(slot, SlotState.CORRUPT)
    fmt, cnt, thash, seq = struct.unpack_from("<BBHH", rec, 1)
    if fmt != FORMAT or cnt != count or thash != table_hash:
        return Slot(slot, SlotState.OTHER, seq, thash)
    words = list(struct.unpack_from("<%dH" % count, rec, 7))
    if descs is not None:
        from .messages import wire_to_raw
        for d, w in zip(descs, words):
            if not d.min <= wire_to_raw(w, d.type) <= d.max:
                return Slot(slot, SlotState.CORRUPT, seq, thash)
    return Slot(slot, SlotState.VALID, seq, thash, words)


def newest(image, count, table_hash, descs=None):
    """The slot in force (a VALID Slot) or None, as the firmware chooses at start-up."""
    a, b = (read_slot(image, k, count, table_hash, descs) for k in (0, 1))
    valid = [s for s in (a, b) if s.state == SlotState.VALID]
    if len(valid) == 2:
        diff = (b.seq - a.seq) & 0xFFFF
        return b if 0 < diff < 0x8000 else a
    return valid[0] if valid else None
