"""Build and run tests/hil/test_edges.c (the harness's edge planner, hil/edges.c) on the
host under AddressSanitizer and UndefinedBehaviorSanitizer."""

import os
import re
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def test_edge_planner(tmp_path):
    exe = tmp_path / "test_edges"
    subprocess.run(["gcc", "-std=c11", "-O1", "-g", "-Wall", "-Wextra", "-Werror",
                    "-fsanitize=address,undefined", "-fno-sanitize-recover=all",
                    "-I" + os.path.join(ROOT, "hil"), "-I" + os.path.join(ROOT, "tests", "fw"),
                    os.path.join(HERE, "test_edges.c"), os.path.join(ROOT, "hil", "edges.c"),
                    "-o", str(exe), "-lm"], check=True, timeout=120)
    p = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "not ok" not in p.stdout, p.stdout + p.stderr
    m = re.search(r"^(\d+) passed, 0 failed$", p.stdout, re.M)
    assert m and int(m.group(1)) > 10
