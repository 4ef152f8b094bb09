"""One exit status per kind of file problem: an output that cannot be written, or
that exists and is kept without --force, is exits.OUTPUT_FILE (6) everywhere -
backup, log, the bring-up log, sim --eeprom - while an input the command cannot
use is exits.INPUT_FILE (3): an EEPROM image of the wrong size (a cart file the
LQR design has no solution for: tests/gyrocart/model/test_cart.py)."""

import subprocess
import sys

from gyrocart import exits


def one_line(err):
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    return lines[0]


def test_an_existing_output_is_an_output_error(gyrocart, device, tmp_path):
    d = device()
    kept = tmp_path / "kept.txt"
    kept.write_text("mine\n")
    for argv in (["backup", kept], ["log", kept, "--duration", "0.2"],
                 ["bringup", "--log", kept, "--answers", "/dev/null"]):
        status, _, err = gyrocart("--port", d.port, *argv)
        assert status == exits.OUTPUT_FILE, (argv, err)
        assert "exists" in one_line(err)
        assert kept.read_text() == "mine\n"


def sim_eeprom(tmp_path, path):
    return subprocess.run([sys.executable, "-m", "gyrocart", "sim", "--pty", "--eeprom", str(path)],
                          capture_output=True, text=True, cwd=str(tmp_path), timeout=60)


def test_sim_eeprom_unwritable_is_an_output_error_and_wrong_size_an_input_error(tmp_path):
    p = sim_eeprom(tmp_path, tmp_path)                          # a directory
    assert p.returncode == exits.OUTPUT_FILE and "--eeprom" in one_line(p.stderr)
    small = tmp_path / "e.bin"
    small.write_bytes(b"\xff" * 100)
    p = sim_eeprom(tmp_path, small)
    assert p.returncode == exits.INPUT_FILE and "exactly" in one_line(p.stderr)

