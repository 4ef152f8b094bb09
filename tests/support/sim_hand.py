"""`gyrocart sim --pty --hand` for the tests that play the person at the cart (the
bring-up bench, the capture and identify tests): start it, read the two paths it prints
(USART0's pty and the hand's), send hand commands and wait for their "ok", and end it
(the EEPROM image is written on the way out).

(Imported by name from the tests, like repo_paths: tests/support; not a conftest.)
"""

import os
import select
import subprocess
import sys
import time


class Sim:
    """`gyrocart sim SCENARIO --pty --hand --speed SPEED --eeprom EEPROM [EXTRA]`:
    .port (USART0), .hand(cmd) -> its "ok" reply, .stop()."""

    def __init__(self, scenario, eeprom, cwd, speed, extra=()):
        self.err = ""
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "gyrocart", "sim", scenario, "--pty", "--hand", "--speed",
             str(speed), "--eeprom", eeprom] + list(extra), stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, cwd=cwd)
        # both paths are printed at once, first thing: the second may already sit in
        # the reader's buffer, so only the first waits on the pipe
        ready, _, _ = select.select([self.proc.stdout], [], [], 60)
        lines = [self.proc.stdout.readline().strip(), self.proc.stdout.readline().strip()] \
            if ready else ["", ""]
        if not all(x.startswith("/dev/") for x in lines):
            self.stop()
            raise AssertionError("gyrocart sim --pty --hand printed %r, stderr %s" % (lines, self.err))
        self.port, hand_path = lines
        self.hfd = os.open(hand_path, os.O_RDWR | os.O_NOCTTY)
        self._buf = b""
        self.err = ""

    def hand(self, cmd, timeout=60):
        os.write(self.hfd, (cmd + "\n").encode())
        end = time.monotonic() + timeout
        while b"\n" not in self._buf:
            r, _, _ = select.select([self.hfd], [], [], max(0.0, end - time.monotonic()))
            if not r:
                raise AssertionError("the hand did not answer %r" % cmd)
            self._buf += os.read(self.hfd, 256)
        line, self._buf = self._buf.split(b"\n", 1)
        reply = line.decode().strip()
        assert reply.startswith("ok"), (cmd, reply)
        return reply

    def stop(self):
        """End the run (the EEPROM image is written on the way out)."""
        if getattr(self, "hfd", None) is not None:
            os.close(self.hfd)
            self.hfd = None
        if self.proc.poll() is None:
            self.proc.terminate()
        try:
            _, self.err = self.proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, self.err = self.proc.communicate()
