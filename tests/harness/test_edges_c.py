"""Build and run tests/harness/test_edges.c (the harness's edge planner, hil/edges.c) on the
host under AddressSanitizer and UndefinedBehaviorSanitizer."""

import re
import subprocess

from repo_paths import make


def test_edge_planner():
    exe, = make("build/host/hil/test_edges")     # tests/tests.mk: host flags, sanitizers
    p = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "not ok" not in p.stdout, p.stdout + p.stderr
    m = re.search(r"^(\d+) passed, 0 failed$", p.stdout, re.M)
    assert m and int(m.group(1)) > 10
