"""Build and run tests/harness/test_plant_c.c (the plant step in C, hil/plant) on the host under
AddressSanitizer and UndefinedBehaviorSanitizer: NaN inputs, counts beyond int64, edge
buffers too small, the brake's coast law over many steps."""

import re
import subprocess

from repo_paths import make


def test_plant_c_under_sanitizers():
    exe, = make("build/host/hil/test_plant_c")     # tests/tests.mk: host flags, sanitizers
    p = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "not ok" not in p.stdout, p.stdout + p.stderr
    m = re.search(r"^(\d+) passed, 0 failed$", p.stdout, re.M)
    assert m and int(m.group(1)) >= 11, p.stdout
