"""Lockstep speed benchmark: the harness driven from Python over pipes, one exchange per
control tick, with a trivial "plant" (both encoders moving, tach pulses, one sample per
step).  Prints simulated seconds per wall second.  Not a test: `make hil-bench`.

    python3 hil/bench_lockstep.py firmware/build/gyrocart.elf [SECONDS] [SAMPLES_PER_STEP]
"""

import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hilclient  # noqa: E402
from gyrocart.hil import board  # noqa: E402


def main():
    elf = sys.argv[1]
    seconds = float(sys.argv[2]) if len(sys.argv) > 2 else 5.0
    per_step = int(sys.argv[3]) if len(sys.argv) > 3 else 1
    tick = board.clock().tick
    steps = int(seconds * 1000)
    with hilclient.Hil(elf) as h:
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
