"""Where things are, and the import paths the HIL helpers need (hil/hilclient.py and the
HIL test helpers tests/harness/link.py, fwstate.py - reused, not copied)."""

import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FW_ELF = os.path.join(ROOT, "firmware", "build", "gyrocart.elf")
SCENARIOS = os.path.join(ROOT, "hil", "scenarios")
FAULT_SCENARIOS = os.path.join(SCENARIOS, "faults")

for p in (os.path.join(ROOT, "hil"), os.path.join(ROOT, "tests", "harness"), os.path.join(ROOT, "host")):
    if p not in sys.path:
        sys.path.insert(0, p)
