"""The pacer: a --pty session's simulated time kept to the wall clock.

Between steps it waits until the wall clock has caught up with the simulated time
(at `speed` simulated seconds per wall second), reading what the person's tool
wrote to the pseudo-terminal meanwhile; the bytes go onto the line at the next step.
"""

import os
import select
import time

from .board import clock

F_CPU = clock().f_cpu         # firmware/board.h


class Pacer:
    def __init__(self, fd, speed, wall0):
        self.fd = fd
        self.speed = speed
        self.wall0 = wall0
        self.pending = b""        # read from the pseudo-terminal, not yet on the line

    def wait(self, ideal, stopping):
        """Until the wall time of ideal cycle `ideal` (or at once when stopping)."""
        target = self.wall0 + (ideal / F_CPU) / self.speed
        while True:
            wait = target - time.perf_counter()
            r, _, _ = select.select([self.fd], [], [], max(0.0, wait))
            if r:
                try:
                    self.pending += os.read(self.fd, 4096)
                except OSError:
                    pass
            if wait <= 0 or stopping:
                break

    def take(self):
        """The bytes read since the last take."""
        data, self.pending = self.pending, b""
        return data

    def send(self, data):
        """What the MCU sent, to the person's tool (a closed terminal drops it)."""
        try:
            os.write(self.fd, data)
        except OSError:
            pass
