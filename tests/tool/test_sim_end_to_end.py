"""Every tuner command end to end against the simulated firmware
(`gyrocart sim --pty`: the real firmware image in simavr on the plant model,
its USART on a pseudo-terminal), through pyserial.

These tests SKIP only while `gyrocart sim` does not exist (the HIL work); the
moment it is registered they run.  Assumed interface: `gyrocart sim --pty`
prints the pty's path as the first line of its standard output and runs
until terminated.  If that differs, adapt `sim_port` below - the tests
themselves do not depend on it.
"""

import json
import math
import os
import re
import select
import subprocess
import sys

import pytest

from gyrocart import cli

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def sim_available():
    parser = cli.build_parser()
    for action in parser._subparsers._group_actions:
        if "sim" in action.choices:
            return True
    return False


@pytest.fixture(scope="module")
def sim_port():
    if not sim_available():
        pytest.skip("`gyrocart sim --pty` does not exist yet (HIL issue): the end-to-end "
                    "tuner tests wait for it")
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "sim", "--pty"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    ready, _, _ = select.select([proc.stdout], [], [], 60)
    line = proc.stdout.readline().strip() if ready else ""
    if not line.startswith("/dev/"):
        proc.kill()
        pytest.fail("`gyrocart sim --pty` did not print a pty path first (got %r)" % line)
    yield line
    proc.terminate()
    proc.communicate(timeout=20)


def run(gyrocart, port, *argv):
    status, out, err = gyrocart("--port", port, *argv)
    assert status == 0, err
    return out


def test_info_params_get_set(gyrocart, sim_port):
    info = json.loads(run(gyrocart, sim_port, "--json", "info"))
    assert info["identity"]["mcu"] == "atmega128"
    rows = json.loads(run(gyrocart, sim_port, "--json", "params"))
    names = re.findall(r'X\(\s*\w+\s*,\s*"(\w+)"', open(ROOT + "/firmware/logic/param_table.h").read())
    assert [r["name"] for r in rows] == names
    run(gyrocart, sim_port, "set", "duty_max=550", "tilt_trim=3")
    assert json.loads(run(gyrocart, sim_port, "--json", "get", "duty_max", "tilt_trim")) == {
        "duty_max": 550, "tilt_trim": 3}
    status, _, _ = gyrocart("--port", sim_port, "set", "duty_max=550", "tilt_trim=999")
    assert status == 18


def test_storage_and_backup(gyrocart, sim_port, tmp_path):
    run(gyrocart, sim_port, "save")
    run(gyrocart, sim_port, "defaults")
    run(gyrocart, sim_port, "load")
    assert json.loads(run(gyrocart, sim_port, "--json", "get", "duty_max")) == {"duty_max": 550}
    f = tmp_path / "b.toml"
    run(gyrocart, sim_port, "backup", f)
    run(gyrocart, sim_port, "defaults")
    run(gyrocart, sim_port, "restore", f)
    assert json.loads(run(gyrocart, sim_port, "--json", "get", "duty_max")) == {"duty_max": 550}
    run(gyrocart, sim_port, "defaults")


def test_arm_balance_stream_log_plot(gyrocart, sim_port, tmp_path):
    run(gyrocart, sim_port, "arm")
    s = json.loads(run(gyrocart, sim_port, "status", "--once", "--json"))
    assert s["state"] != 0
    out = run(gyrocart, sim_port, "stream", "--count", "20", "--json")
    assert len(out.splitlines()) == 20
    log = tmp_path / "run.csv"
    run(gyrocart, sim_port, "log", log, "--duration", "2")
    assert "# end received=" in log.read_text()
    png = tmp_path / "run.png"
    run(gyrocart, sim_port, "plot", log, "--output", png)
    assert png.stat().st_size > 1000


def test_design_push_and_step(gyrocart, sim_port, tmp_path):
    cart = os.path.join(ROOT, "host", "gyrocart", "data", "scaled-cart.toml")
    d = json.loads(run(gyrocart, sim_port, "--json", "design", "--cart", cart, "--gains",
                       "K_alpha=-0.3,C_alpha=0.05,K_phi=1.2", "--push"))
    assert d["stable"] and d["pushed"]
    got = json.loads(run(gyrocart, sim_port, "--json", "get", *d["firmware"]))
    assert got == d["firmware"]
    run(gyrocart, sim_port, "arm")
    r = json.loads(run(gyrocart, sim_port, "--json", "step", "--m2", "10", "--cart", cart,
                       "--no-plot"))
    assert r["m2_restored"] == 0 and math.isfinite(r["rms_diff_phi_deg"])
    run(gyrocart, sim_port, "disarm")
