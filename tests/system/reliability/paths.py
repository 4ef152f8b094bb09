"""Where things are, and the import paths the reliability checks need - also when `make
reliability` runs them outside pytest: tests/support (repo_paths: the repository's root),
the harness tests' helpers (tests/harness/link.py, fwstate.py - reused, not copied) and
tests/support/hilclient.py (what they use besides the package's harness client)."""

import os
import sys

_TESTS = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
for p in (os.path.join(_TESTS, "support"), os.path.join(_TESTS, "harness")):
    if p not in sys.path:
        sys.path.insert(0, p)

import repo_paths  # noqa: E402

ROOT = str(repo_paths.ROOT)
FW_ELF = str(repo_paths.FW_ELF)
SCENARIOS = os.path.join(ROOT, "hil", "scenarios")
FAULT_SCENARIOS = os.path.join(SCENARIOS, "faults")
