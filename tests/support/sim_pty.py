"""`gyrocart sim --pty` as a test fixture's engine: start it, wait for the pty path it
prints first, and always end it (it asks its harness to quit and saves the EEPROM).

(Imported by name from the tests, like repo_paths: tests/support; not a conftest.)
"""

import contextlib
import select
import subprocess
import sys

import pytest


@contextlib.contextmanager
def running_sim(tmp, speed):
    """Yield the pty path of a `gyrocart sim --pty --speed SPEED` run with its EEPROM
    file in the directory `tmp`; terminated (killed after 20 s) when the block ends."""
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "sim", "--pty", "--speed", str(speed),
                             "--eeprom", str(tmp / "eeprom.bin")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(tmp))
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        line = proc.stdout.readline().strip() if ready else ""
        if not line.startswith("/dev/"):
            pytest.fail("`gyrocart sim --pty` did not print a pty path first (got %r)" % line)
        yield line
    finally:
        proc.terminate()
        try:
            proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
