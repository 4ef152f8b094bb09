"""Run the host builds of the firmware's pure-module tests (tests/firmware/unit/test_*.c).

`make test` builds each tests/firmware/unit/test_NAME.c, linked with every module of
firmware/logic, under AddressSanitizer and UndefinedBehaviorSanitizer into
build/host/unit/test_NAME.  Each prints one line per check ("ok N - ..." or
"not ok N - ...") and a closing "P passed, F failed"; a sanitizer report aborts it.
"""

import os
import re
import subprocess

import pytest

from repo_paths import HOST_UNIT, ROOT

SOURCES = sorted((ROOT / "tests" / "firmware" / "unit").glob("test_*.c"))


@pytest.mark.parametrize("source", SOURCES, ids=[s.stem for s in SOURCES])
def test_c_unit(source):
    exe = HOST_UNIT / source.stem
    if not exe.exists():
        pytest.fail("%s was not built: run the tests through `make test`" % exe)
    env = dict(os.environ, ASAN_OPTIONS="abort_on_error=0:detect_leaks=1",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1")
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300, env=env)
    out = proc.stdout
    failed = [line for line in out.splitlines() if line.startswith("not ok")]
    summary = re.search(r"^(\d+) passed, (\d+) failed$", out, re.M)
    assert proc.returncode == 0 and not failed and summary, (
        "exit %d\n%s\n--- stderr ---\n%s" % (proc.returncode, "\n".join(failed) or out[-3000:], proc.stderr[-3000:]))
    assert int(summary.group(1)) > 0, "the program ran no check"
    assert int(summary.group(2)) == 0
