"""Progress messages for long work, on stderr, when a person watches (a terminal) or when
GYROCART_PROGRESS=1 asks for them; never on stdout, which --json keeps for its document."""

import os
import sys


def progress_enabled():
    """Progress goes to stderr when a person watches it (a terminal), or when
    GYROCART_PROGRESS=1 asks for it."""
    return sys.stderr.isatty() or os.environ.get("GYROCART_PROGRESS") == "1"


def progress(text):
    if progress_enabled():
        print("gyrocart: " + text, file=sys.stderr, flush=True)
