"""Names of the supervisor's states, fault flags and refusal reasons.

The firmware sends these as numbers (docs/protocol.md, "ARM/DISARM/CLEAR_FAULT";
enum sup_state, SUP_F_* and enum sup_result in firmware/logic/supervisor.h).
The wire carries no names, so this is the host's copy; tests/gyrocart/device/test_names.py
checks it against supervisor.h so that the two cannot drift apart.
"""

STATES = {0: "INIT", 1: "SPINUP", 2: "READY", 3: "BALANCING", 4: "FALLEN", 5: "FAULT"}

FAULT_FLAGS = {                      # bit -> (name, what it means)
    0x0001: ("FALLEN", "|phi| reached phi_limit while balancing"),
    0x0002: ("GIMBAL_LIMIT", "|alpha| beyond alpha_limit while balancing"),
    0x0004: ("THERMAL_GIMBAL", "gimbal H-bridge thermal flag"),
    0x0008: ("THERMAL_WHEEL", "flywheel H-bridge thermal flag"),
    0x0010: ("ENC_TILT", "tilt encoder: too many illegal transitions"),
    0x0020: ("ENC_GIMBAL", "gimbal encoder: too many illegal transitions"),
    0x0040: ("DEADLINE", "a control tick missed its deadline"),
    0x0080: ("WHEEL_STALL", "flywheel stalled"),
    0x0100: ("WHEEL_SLOW", "flywheel fell below wheel_arm while balancing"),
    0x0200: ("RESET", "reset while balancing, not re-armed"),
    0x0400: ("WHEEL_LOW", "warning, not latched: balancing below wheel_arm on the lowest "
                          "scheduled gains (fault below wheel_arm - wheel_sag)"),
}

REASONS = {                          # enum sup_result -> (name, what it means)
    0: ("NONE", "no command"),
    1: ("OK", "done"),
    2: ("BAD_STATE", "not allowed in this state"),
    3: ("NO_INDEX", "the tilt encoder's index has not been seen: tip the cart through "
                    "upright once"),
    4: ("WHEEL_SLOW", "the flywheel is below wheel_arm (or not measured yet)"),
    5: ("TILT", "|phi| >= phi_limit: hold the cart upright"),
    6: ("GIMBAL", "|alpha| > alpha_limit: centre the gimbal"),
    7: ("FAULT_ACTIVE", "a fault condition is present"),
    8: ("BAD_CMD", "unknown command"),
}

INIT, SPINUP, READY, BALANCING, FALLEN, FAULT = range(6)


def state_name(state):
    return STATES.get(state, "state %d" % state)


def fault_names(mask):
    """'FALLEN|WHEEL_STALL', or 'none'; unknown bits as hex."""
    names = [n for bit, (n, _) in sorted(FAULT_FLAGS.items()) if mask & bit]
    rest = mask & ~sum(FAULT_FLAGS)
    if rest:
        names.append("0x%04X" % rest)
    return "|".join(names) if names else "none"


def fault_list(mask):
    """[(name, meaning)] of the flags set in mask."""
    return [(n, what) for bit, (n, what) in sorted(FAULT_FLAGS.items()) if mask & bit]


def reason_name(reason):
    return REASONS.get(reason, ("reason %d" % reason, ""))[0]


def reason_text(reason):
    """'NO_INDEX (the tilt encoder's index has not been seen: ...)'."""
    name, what = REASONS.get(reason, ("reason %d" % reason, ""))
    return "%s (%s)" % (name, what) if what else name
