"""Paths of the repository and its build outputs, for every test module: the one
definition of the repository's root.

(Imported by name from the tests - pytest.ini puts tests/support on sys.path; not a
conftest, because several conftest.py files share that module name and shadow each other.)
"""

import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
FW_ELF = ROOT / "firmware" / "build" / "gyrocart.elf"
HOST_BUILD = ROOT / "build" / "host"
HOST_UNIT = HOST_BUILD / "unit"          # the host builds of tests/firmware/unit/test_*.c


def make(*targets, **variables):
    """Build TARGETS with the project's make (tests/tests.mk and the Makefile hold every C
    build and its flags); VARIABLES are passed as NAME=VALUE.  Returns the targets as
    paths under ROOT.  A failed build fails the test with make's output."""
    import subprocess

    import pytest

    cmd = ["make", "-s", "--no-print-directory"] + ["%s=%s" % kv for kv in variables.items()]
    r = subprocess.run(cmd + [str(t) for t in targets], cwd=ROOT, capture_output=True, text=True)
    if r.returncode:
        pytest.fail("make %s failed:\n%s%s" % (" ".join(map(str, targets)), r.stdout, r.stderr[-4000:]))
    return [ROOT / t for t in targets]
