"""The simulated cart keeps an acknowledged save as the chip does.

- `gyrocart sim --pty --eeprom PATH` refuses, before it starts, a PATH where no
  image can be written (else every `save` would be acknowledged and lost).
- The image is written through: a SIGKILL right after an acknowledged `save`
  (no clean exit, no chance to write at the end) loses nothing; the next boot
  of the sim has the saved set.
"""

import json
import os
import select
import signal
import subprocess
import sys

import pytest

from gyrocart import exits


def start_sim(tmp_path, eeprom):
    """A `gyrocart sim --pty` in its own process group; returns (proc, pty path)."""
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "sim", "--pty", "--speed", "4",
                             "--eeprom", str(eeprom)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=str(tmp_path), start_new_session=True)
    ready, _, _ = select.select([proc.stdout], [], [], 60)
    line = proc.stdout.readline().strip() if ready else ""
    if not line.startswith("/dev/"):
        kill(proc)
        pytest.fail("`gyrocart sim --pty` did not print a pty path first (got %r)" % line)
    return proc, line


def kill(proc):
    """SIGKILL the sim and everything it started: no exit handler runs."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    proc.communicate(timeout=20)


@pytest.mark.parametrize("path", ["/nonexistent-dir/e.bin", "/dev/null/e.bin"])
def test_an_eeprom_path_that_cannot_be_written_is_refused_at_start(tmp_path, path):
    p = subprocess.run([sys.executable, "-m", "gyrocart", "sim", "--pty", "--eeprom", path],
                       capture_output=True, text=True, cwd=str(tmp_path), timeout=60)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == exits.OUTPUT_FILE and p.stdout == "", (p.returncode, p.stdout, p.stderr)
    assert len(lines) == 1 and lines[0].startswith("gyrocart: --eeprom %s: cannot write" % path), p.stderr


def test_an_acknowledged_save_survives_a_kill(gyrocart, tmp_path):
    image = tmp_path / "eeprom.bin"
    proc, port = start_sim(tmp_path, image)
    try:
        status, _, err = gyrocart("--port", port, "set", "k_phi=1.5", "duty_max=555")
        assert status == 0, err
        status, out, err = gyrocart("--port", port, "save")
        assert status == 0 and out.startswith("saved: EEPROM slot A"), (out, err)
    finally:
        kill(proc)                                      # at once after the acknowledgement
    assert image.stat().st_size == 4096
    proc, port = start_sim(tmp_path, image)
    try:
        status, out, err = gyrocart("--port", port, "--json", "get", "k_phi", "duty_max")
        assert status == 0, err
        assert json.loads(out) == {"k_phi": 1.5, "duty_max": 555}
    finally:
        kill(proc)
