"""Fixtures of the host tool's tests: real pseudo-terminals and the stand-in
device (the firmware's dispatcher compiled for the host, tests/gyrocart/tool/pty_device.c).
The `gyrocart` commands run in-process through the fixture of tests/conftest.py.

Every test here talks through a real pty with pyserial; none uses a mock
transport.  What the stand-in device is and is not: see pty_device.c.
"""

import os
import select
import subprocess

import pytest

from repo_paths import make



@pytest.fixture(scope="session")
def pty_device_exe():
    """The stand-in device, built by make (tests/tests.mk: the host flags, sanitizers on)."""
    exe, = make("build/host/tool/pty_device")
    return str(exe)


class PtyDevice:
    """A running stand-in device; `port` is its pty slave."""

    def __init__(self, exe, opts):
        self.proc = subprocess.Popen([exe] + list(opts), stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        ready, _, _ = select.select([self.proc.stdout], [], [], 10)
        if not ready:
            self.proc.kill()
            pytest.fail("pty_device did not start")
        self.port = self.proc.stdout.readline().strip()
        self.events = None

    def stop(self):
        """Stop it; returns its event lines.  It must exit cleanly (sanitizers)."""
        if self.events is None:
            self.proc.terminate()
            _, err = self.proc.communicate(timeout=10)
            assert self.proc.returncode == 0, "pty_device failed:\n" + err
            self.events = err.splitlines()
        return self.events


@pytest.fixture
def device(pty_device_exe):
    """device(*options) starts a stand-in device; all are stopped after the test."""
    started = []

    def start(*opts):
        d = PtyDevice(pty_device_exe, opts)
        started.append(d)
        return d
    yield start
    for d in started:
        d.stop()


@pytest.fixture
def pty_pair():
    """A bare pty (master fd, slave path) with nothing behind it."""
    master, slave = os.openpty()
    path = os.ttyname(slave)
    yield master, path
    os.close(slave)
    os.close(master)
