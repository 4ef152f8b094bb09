"""Lockstep speed benchmark: the harness driven from Python over pipes, one exchange per
control tick, with a trivial "plant" (both encoders moving, tach pulses, one sample per
step).  Prints simulated seconds per wall second.  Not a test: `make hil-bench`.

    python -m gyrocart.bench.lockstep firmware/build/gyrocart.elf [SECONDS] [SAMPLES_PER_STEP]
"""

import math
import sys
import time

from gyrocart.hil import board
from gyrocart.hil.harness import Harness


def main():
    elf = sys.argv[1]
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 5.0
    per_step = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    tick = board.clock().tick
    steps = int(seconds * 1000)
    with Harness(elf, pin=False) as h:         # not pinned to a core, as before
        t0 = time.perf_counter()
        for k in range(steps):
            samples = []
            for j in range(1, per_step + 1):
                t = (k + j / per_step) * 1e-3
                samples.append((tick * j // per_step, 200.0 * math.sin(2 * math.pi * 0.5 * t)))
            h.step(tick, tilt=samples, gimbal=[(o, -p) for o, p in samples],
                   wheel=[(tick, 7.3 * (k + 1))])
        wall = time.perf_counter() - t0
    print("lockstep: %.1f simulated s in %.2f wall s = %.1fx real time "
          "(1 exchange per 1 ms tick, %d samples per encoder per step)"
          % (seconds, wall, seconds / wall, per_step))


if __name__ == "__main__":
    main()
