"""Reading what the cart reports: names of STATUS bits, the telemetry channels
and the count of telemetry frames lost (the records themselves are the
dataclasses of gyrocart.protocol.messages)."""

import dataclasses

from . import names

# STATUS reset_cause bits (MCUCSR at start-up).
RESET_CAUSE_BITS = ((0, "power-on"), (1, "external"), (2, "brown-out"), (3, "watchdog"), (4, "JTAG"))
# STATUS boot_flags bits.
BOOT_FLAG_BITS = ((0, "defaults"), (1, "eeprom-blank"), (2, "eeprom-corrupt"), (3, "eeprom-other-table"))


def bit_names(value, table):
    """Names of the bits set in `value` (empty list if none)."""
    return [name for bit, name in table if value & (1 << bit)]


def status_dict(st):
    """A StatusReport as a dict with the bit fields also spelled out."""
    d = dataclasses.asdict(st)
    d["reset_cause_names"] = bit_names(st.reset_cause, RESET_CAUSE_BITS)
    d["boot_flag_names"] = bit_names(st.boot_flags, BOOT_FLAG_BITS)
    d["state_name"] = names.state_name(st.state)
    d["fault_names"] = [n for n, _ in names.fault_list(st.faults)]
    return d


# Telemetry channels (fields of messages.Telemetry after seq), with units.
TELEMETRY_CHANNELS = (
    ("tick", "tick"), ("phi", "count"), ("alpha", "count"), ("phi_rate_q8", "count/tick/256"),
    ("alpha_rate_q8", "count/tick/256"), ("command", "duty"), ("wheel_rpm", "rpm"),
    ("state", ""), ("faults", "flags"), ("cycles", "cycles"),
)
CHANNEL_NAMES = tuple(name for name, _ in TELEMETRY_CHANNELS)
CHANNEL_UNITS = dict(TELEMETRY_CHANNELS)


class SeqTracker:
    """Counts telemetry frames lost on the way from gaps in the u16 frame counter.

    The firmware adds 1 per frame sent *or dropped*, so every missing number
    is a lost frame, whether the firmware dropped it (transmit ring full) or
    the link did (CRC error, overrun).  A counter that goes backwards (or
    repeats) is not counted as loss: it is a duplicate or a restart, which
    the stream recognises from the tick.
    """

    def __init__(self):
        self.last = None
        self.received = 0
        self.lost = 0

    def update(self, seq):
        """Account for one received frame; returns how many were lost before it."""
        gap = 0
        if self.last is not None:
            delta = (seq - self.last) & 0xFFFF
            if 0 < delta < 0x8000:
                gap = delta - 1
        self.last = seq
        self.received += 1
        self.lost += gap
        return gap
