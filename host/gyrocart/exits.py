"""The exit statuses of the `gyrocart` command: one table for every subcommand.

Each error class takes its `exit_status` from here, and the commands that end
without an exception (a failed check) return a number from here, so no two
meanings share a number.  docs/usage.md shows this table; a test keeps the two
the same.
"""

OK = 0
OTHER = 1
USAGE = 2
INPUT_FILE = 3
PROTOCOL = 4
CHECK_FAILED = 5
OUTPUT_FILE = 6
DEVICE = 9
NO_SUCH_PORT = 10
PORT_BUSY = 11
PORT_PERMISSION = 12
HANDSHAKE = 13
TIMEOUT = 14
RESET = 15
REFUSED = 16
VERIFY = 17
PARAMETER = 18
FIRMWARE_MISMATCH = 19
NO_MODEL = 20
UNSTABLE_GAINS = 21
PORT_LOST = 22
SPINUP_TIMEOUT = 23
BRINGUP_INCOMPLETE = 24
INTERRUPTED = 130

TABLE = (
    (OK, "done"),
    (OTHER, "other error"),
    (USAGE, "usage: wrong option or argument, no command, no port given"),
    (INPUT_FILE, "input file missing, malformed or too large, or a cart file the model can "
                 "design no gains for"),
    (PROTOCOL, "the device sent a frame that breaks the protocol (`gyrocart.protocol.ProtocolError`)"),
    (CHECK_FAILED, "a check the command ran did not pass: a `sim` criterion, a `model schedule` "
                   "that fails its damping or decay bound, a `design` whose set does not come to "
                   "rest on the nonlinear plant"),
    (OUTPUT_FILE, "an output file or directory cannot be written, or exists and is kept "
                  "(backup, log, bring-up log: --force) - checked before the work starts"),
    (DEVICE, "other link error"),
    (NO_SUCH_PORT, "no such port, or the path is not a serial port"),
    (PORT_BUSY, "port busy: open in another program"),
    (PORT_PERMISSION, "permission denied opening the port (on Linux: join the `dialout` group)"),
    (HANDSHAKE, "handshake failed: no answer (wrong device, not powered) or bytes but no valid "
                "frame (wrong baud rate, not a gyrocart), or another protocol version"),
    (TIMEOUT, "timeout: no reply after the bounded retries (1 + `--retries` attempts of "
              "`--timeout` s); for a change, \"may or may not have applied it\""),
    (RESET, "the cart restarted during the command (its BOOT frame arrived, its uptime went "
            "back, or a reset counter went up); unsaved values are lost"),
    (REFUSED, "the firmware refused the request (busy saving, refused arming - the reason by "
              "name, range)"),
    (VERIFY, "the firmware's acknowledgement or read-back differs from what was asked"),
    (PARAMETER, "unknown parameter name or value out of range - nothing was sent"),
    (FIRMWARE_MISMATCH, "backup does not fit this firmware (names gone, values out of range) - "
                        "nothing applied"),
    (NO_MODEL, "the plant model (`gyrocart.model`) is not available (design, step `--cart`)"),
    (UNSTABLE_GAINS, "designed gains unstable as the firmware would hold them - not pushed"),
    (PORT_LOST, "the port went away during the command (adapter unplugged)"),
    (SPINUP_TIMEOUT, "`arm`: the flywheel did not bring the cart to READY within `--wait` seconds"),
    (BRINGUP_INCOMPLETE, "`bringup`: the session ended (quit, save declined, answers ran out) "
                         "before anything was written"),
    (INTERRUPTED, "interrupted (Ctrl-C)"),
)


def markdown_table():
    """The table as docs/usage.md shows it."""
    return "\n".join(["| status | meaning |", "|---|---|"] +
                     ["| %d | %s |" % row for row in TABLE])
