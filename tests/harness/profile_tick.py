"""Profile the control tick of the real firmware in a given state (make hil-profile):
the harness with --profile, driven through the protocol by tests/harness/link.py to
BALANCING (index seen, flywheel at speed, default parameters), then N ticks there.
Only the BALANCING ticks are counted: the profile is restarted once balancing.

    .venv/bin/python tests/harness/profile_tick.py firmware/build/gyrocart.elf [TICKS]
"""

import os
import sys
import tempfile

# run as a script: its own directory (link.py, fwstate.py) is on sys.path; hilclient and
# repo_paths are in tests/support
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "support"))

import hilclient  # noqa: E402
import link  # noqa: E402
from fwstate import TICK  # noqa: E402
from gyrocart.bench import profile_report  # noqa: E402


def run(elf, syms, path, n):
    names = [v for v in ("last_out", "timing") if v in syms]
    with link.Cart(elf, syms, names, extra=["--profile", path]) as c:
        c.boot()
        link.balancing(c)
        c.step(10 * TICK)
        # checked before the profiled ticks, identically in both runs (see main)
        assert c.status_state() == 3, "not BALANCING"
        for _ in range(n):
            # a little tilt motion (edges during the tick, no index crossing)
            c.step(TICK, tilt=[(TICK // 2, 3.5), (TICK, 1.5)])
        return c.state.get("timing")


def main(elf, n):
    syms = hilclient.symbols(elf)
    with tempfile.TemporaryDirectory() as d:
        # The harness is deterministic: the profile of N balancing ticks is the
        # difference of a run with N and the same run with 0.
        a, b = os.path.join(d, "a.txt"), os.path.join(d, "b.txt")
        run(elf, syms, a, 0)
        t = run(elf, syms, b, n)
        print("firmware's own figures after the run: cycles_last %d, cycles_max %d"
              % (t["cycles_last"], t["cycles_max"]))
        profile_report.report(elf, b, minus=a)
        profile_report.by_line(elf, b, minus=a)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 1000)
