"""`gyrocart sim` end to end: outputs (CSV, PNG, VCD, JSON), the summary, exit statuses."""

import csv
import json
import os
import subprocess
import sys

from gyrocart import exits
from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)


def sim(args, hil_binary, cwd):
    env = dict(os.environ, GYROCART_HIL=hil_binary)
    return subprocess.run([sys.executable, "-m", "gyrocart", "sim"] + args, capture_output=True,
                          text=True, env=env, cwd=str(cwd))


def test_outputs_and_summary(hil_elf, hil_binary, tmp_path):
    out = tmp_path / "sim-output"
    p = sim(["balance", "--duration", "0.5", "--elf", hil_elf, "--out", str(out),
             "--vcd", str(tmp_path / "run.vcd"), "--json"], hil_binary, tmp_path)
    assert p.returncode in (0, exits.CHECK_FAILED), p.stderr   # criteria not met in 0.5 s
    summary = json.loads(p.stdout)
    for key in ("settled", "settle_time_s", "max_abs_phi_deg", "final_state", "criteria", "passed"):
        assert key in summary
    rows = list(csv.reader(open(out / "run.csv")))
    assert rows[0][:4] == ["t[s]", "phi[rad]", "tilt[rad]", "alpha[rad]"]
    assert len(rows) > 600                            # 0.2 s hold + 0.5 s, one row per tick
    assert (out / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    vcd = (tmp_path / "run.vcd").read_text()
    assert "$enddefinitions $end" in vcd and "$var real 64" in vcd and "\n#1000\n" in vcd


def test_failed_criteria_exit_4_and_say_so(hil_elf, hil_binary, tmp_path):
    # 0.3 s is too short for the 1 s settle: the summary must say FAIL and the status be 4
    p = sim(["balance", "--duration", "0.3", "--elf", hil_elf], hil_binary, tmp_path)
    assert p.returncode == exits.CHECK_FAILED, p.stderr
    assert "FAIL settle_within_s" in p.stdout and "settled:" in p.stdout and "max |phi|" in p.stdout


def test_bad_scenario_is_one_line_and_exit_3(hil_binary, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nduration = 1.0\n[initial]\nphi_deg = 2.0\n')
    p = sim([str(bad)], hil_binary, tmp_path)
    assert p.returncode == 3
    assert p.stderr.strip() == "gyrocart: %s: initial.alpha_deg: missing key" % bad


def test_list(hil_binary, tmp_path):
    p = sim(["--list"], hil_binary, tmp_path)
    assert p.returncode == 0 and "unstable" in p.stdout and "balance" in p.stdout
