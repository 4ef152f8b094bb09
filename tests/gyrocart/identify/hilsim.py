"""The simulated cart on the bench for identify: `gyrocart sim SCENARIO --pty --hand` on
hil/scenarios/bringup.toml (the flywheel at rest, the cart held upright, nothing sent to
the firmware) with a cart file of our choosing: the truth.  .port is USART0, .hand(cmd)
sends a hand command and waits for its "ok" (hil/hand.py: `gimbal free`, `gimbal 0`)."""

import os
import select
import subprocess
import sys
import time

from repo_paths import ROOT

SCENARIO = os.path.join(ROOT, "hil", "scenarios", "bringup.toml")
ELF = os.path.join(ROOT, "firmware", "build", "gyrocart.elf")
HIL = os.path.join(ROOT, "hil", "build", "gyrocart-hil")
SPEED = 30.0


def write_scenario(path, cart_path):
    with open(SCENARIO) as f:
        text = f.read()
    with open(path, "w") as f:
        f.write('cart = "%s"\n' % cart_path + text)
    return path


class Sim:
    def __init__(self, scenario, cwd, eeprom, extra=()):
        self.err = ""
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "gyrocart", "sim", scenario, "--pty", "--hand", "--speed",
             str(SPEED), "--eeprom", eeprom] + list(extra), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            text=True, cwd=cwd)
        ready, _, _ = select.select([self.proc.stdout], [], [], 60)
        lines = [self.proc.stdout.readline().strip(), self.proc.stdout.readline().strip()] \
            if ready else ["", ""]
        if not all(x.startswith("/dev/") for x in lines):
            self.stop()
            raise AssertionError("gyrocart sim --pty --hand printed %r: %s" % (lines, self.err))
        self.port, hand_path = lines
        self.hfd = os.open(hand_path, os.O_RDWR | os.O_NOCTTY)
        self._buf = b""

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
