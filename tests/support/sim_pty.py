"""`gyrocart sim --pty` as a test fixture's engine: start it, wait for the pty path it
prints first, and always end it (it asks its harness to quit and saves the EEPROM).

(Imported by name from the tests, like repo_paths: tests/support; not a conftest.)
"""

import contextlib
import json
import select
import subprocess
import sys

import pytest

# The connection options a test's tool commands give the sim.  The tool's default reply
# timeout (0.1 s, four attempts) is for a cart on a cable, which answers within a
# millisecond; the sim shares this machine with the suite's other workers and can be
# starved of the CPU for longer than that.  A test of timeouts gives its own --timeout
# after these (the last one given is the one in force).
def port_args(port):
    return ["--port", port, "--timeout", "1"]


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


# What a test of the tool against the sim checks of a command run as g(*argv) ->
# (status, stdout, stderr): one definition for every such test module.
def ok(g, *argv):
    """stdout of a command that must succeed."""
    status, out, err = g(*argv)
    assert status == 0, (argv, err)
    return out


def js(g, *argv):
    """The JSON a command that must succeed prints with --json."""
    return json.loads(ok(g, "--json", *argv))


def one_line(err):
    """The one line a refused command writes to stderr."""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    return lines[0]
