"""Errors a user can cause, each with its own exit status.

The command line prints `gyrocart: <message>` and exits with `exit_status`;
no traceback is shown for these.  Anything else is a bug and keeps its traceback.
"""


class GyrocartError(Exception):
    """Base of every user-facing error."""

    exit_status = 1


class UsageError(GyrocartError):
    """A wrong argument or option value."""

    exit_status = 2


class InputFileError(GyrocartError):
    """A missing, unreadable or malformed input file (cart, scenario, backup)."""

    exit_status = 3
