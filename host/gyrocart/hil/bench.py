"""Speed of the HIL (a benchmark, not a test): `make bench`, or

    python -m gyrocart.hil.bench [--elf F] [--seconds S] [--repeat N]

Prints simulated seconds per wall second of
  harness    the harness running the same firmware with no plant (gyrocart-hil --free-run),
  hil        the default scenario in full lockstep with the plant, the harness in this
             process (gyrocart.hil.inproc, what `gyrocart sim` uses when it is built),
  hil-pipes  the same with the gyrocart-hil program over pipes, both processes on one CPU,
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


def lockstep(elf, seconds, pin, inprocess=False):
    from .runner import Runner
    from .scenario import load_scenario
    scn = load_scenario("balance", repo_root()).with_(duration=seconds)
    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    run = Runner(scn, elf, pin=pin, inprocess=inprocess).run()
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    n = max(1, len(run.rows["t"]))
    child = (c1.ru_utime + c1.ru_stime - c0.ru_utime - c0.ru_stime) / n * 1e6
    me = run.cpu_s / n * 1e6
    return run.sim_s / run.wall_s, child, me


class _StubHarness:
    """Stands in for the harness process: answers every step at once with the bridge
    driving the gimbal at 2 % and the flywheel at 90 %, the tick advancing.  Measures
    what the Python side (plant and coupling) costs per exchange by itself."""

    def __init__(self, elf, watch=(), **kw):
        from . import harness as H
        from .runner import _phase_watch
        from .symbols import data_symbols
        self.H = H
        self.watch_len = sum(n for _, n in watch)
        # the runner's watch, as the firmware's layouts make it: ticks, the tick's duration,
        # tick_in.tick, then the encoder counts and errors
        self.fmt = _phase_watch(data_symbols(elf), elf)[2]
        self.n_fields = len(self.fmt.unpack(bytes(self.fmt.size)))
        self.cycle = self.ideal = 0
        self.cpu = None
        self.ticks = 0

    def step(self, cycles, **kw):
        H = self.H
        self.ideal += cycles
        self.cycle = self.ideal
        self.ticks += 1
        watch = self.fmt.pack(self.ticks, 320, self.ticks, *[0] * (self.n_fields - 3))[:self.watch_len]
        return H.StepOut(False, self.cycle, 0, 0, H.PIN_GIMBAL_DIR | H.PIN_WHEEL_DIR, 799, 16, 720,
                         0, 0, 0, (), watch)

    def close(self):
        pass


def python_alone(elf, seconds):
    from . import runner
    from .scenario import load_scenario
    scn = load_scenario("balance", repo_root()).with_(duration=seconds)
    real = runner.H.Harness
    runner.H.Harness = _StubHarness
    try:
        run = runner.Runner(scn, elf, inprocess=False).run()
    finally:
        runner.H.Harness = real
    return run.cpu_s / max(1, len(run.rows["t"])) * 1e6


def _inproc_available():
    from .inproc import available
    return available()


def main(argv=None):
    ap = argparse.ArgumentParser(prog="gyrocart.hil.bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--elf", default=os.path.join(repo_root(), "firmware", "build", "gyrocart.elf"))
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args(argv)
    binary = default_harness_path()
    t0 = time.time()
    harness = max(free_run(binary, a.elf, a.seconds) for _ in range(a.repeat))
    inproc = [lockstep(a.elf, a.seconds, False, True) for _ in range(a.repeat)] \
        if _inproc_available() else []
    pinned = [lockstep(a.elf, a.seconds, True) for _ in range(a.repeat)]
    free = [lockstep(a.elf, a.seconds, False) for _ in range(a.repeat)]
    best = max(pinned)
    print("HIL speed, simulated s per wall s (best of %d, %g s runs, %d CPUs, load %.2f):"
          % (a.repeat, a.seconds, os.cpu_count(), os.getloadavg()[0]))
    print("  harness alone (same firmware, no plant): %6.1fx" % harness)
    if inproc:
        bi = max(inproc)
        print("  HIL lockstep, harness in-process:        %6.1fx   (target 20x)" % bi[0])
        print("    CPU per 1 ms exchange, harness and Python together: %.0f us" % bi[2])
    print("  HIL lockstep over pipes, pinned to one CPU: %6.1fx" % best[0])
    print("  HIL lockstep over pipes, not pinned:     %6.1fx" % max(free)[0])
    print("    CPU per 1 ms exchange over pipes: harness %.0f us, Python (plant + coupling) %.0f us;"
          " 20x leaves 50 us for both" % (best[1], best[2]))
    print("  Python side alone (harness replaced by a stub): %.0f us per exchange"
          % min(python_alone(a.elf, a.seconds) for _ in range(a.repeat)))
    print("  (%.0f s)" % (time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
