"""Speed of the HIL (a benchmark, not a test): `make bench`, or

    python -m gyrocart.hil.bench [--elf F] [--seconds S] [--repeat N]

Prints simulated seconds per wall second of
  harness    the harness running the same firmware with no plant (gyrocart-hil --free-run),
  hil        the default scenario in full lockstep with the plant, both processes on one CPU,
  hil-free   the same without pinning,
each the best of --repeat runs (other load on the machine only ever slows a run down),
and where the time of one lockstep exchange goes (CPU time of each process per tick).
The target is hil >= 20 with the MCU fully simulated (20 kHz PWM and all).
"""

import argparse
import os
import re
import resource
import subprocess
import sys
import time

from .harness import default_harness_path, repo_root


def free_run(binary, elf, seconds):
    p = subprocess.run([binary, "--free-run", str(seconds), elf], capture_output=True, text=True)
    m = re.search(r"= ([\d.]+)x real time", p.stderr)
    if not m:
        raise SystemExit("free-run failed: %s" % p.stderr.strip())
    return float(m.group(1))


def lockstep(elf, seconds, pin):
    from .runner import Runner
    from .scenario import load_scenario
    scn = load_scenario("balance", repo_root()).with_(duration=seconds)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    s0 = resource.getrusage(resource.RUSAGE_SELF)
    run = Runner(scn, elf, pin=pin).run()
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    s1 = resource.getrusage(resource.RUSAGE_SELF)
    n = max(1, len(run.rows["t"]))
    child = (c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) / n * 1e6
    me = (s1.ru_utime + s1.ru_stime - s0.ru_utime - s0.ru_stime) / n * 1e6
    return run.sim_s / run.wall_s, child, me


def main(argv=None):
    ap = argparse.ArgumentParser(prog="gyrocart.hil.bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", default=os.path.join(repo_root(), "firmware", "build", "gyrocart.elf"))
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    binary = default_harness_path()
    t0 = time.time()
    harness = max(free_run(binary, a.elf, a.seconds) for _ in range(a.repeat))
    pinned = [lockstep(a.elf, a.seconds, True) for _ in range(a.repeat)]
    free = [lockstep(a.elf, a.seconds, False) for _ in range(a.repeat)]
    best = max(pinned)
    print("HIL speed, simulated s per wall s (best of %d, %g s runs, %d CPUs, load %.2f):"
          % (a.repeat, a.seconds, os.cpu_count(), os.getloadavg()[0]))
    print("  harness alone (same firmware, no plant): %6.1fx" % harness)
    print("  HIL lockstep, pinned to one CPU:         %6.1fx   (target 20x)" % best[0])
    print("  HIL lockstep, not pinned:                %6.1fx" % max(free)[0])
    print("  CPU per 1 ms exchange: harness %.0f us, Python (plant + coupling) %.0f us"
          % (best[1], best[2]))
    print("  (%.0f s)" % (time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
