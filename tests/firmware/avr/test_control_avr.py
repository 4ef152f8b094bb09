"""The control modules as the AVR runs them (tests/firmware/avr/control/, simavr).

Builds tests/firmware/avr/control/bench_control.c with the firmware's own compiler flags
(tests/tests.mk) for the ATmega128 and runs it in simavr through
tests/firmware/avr/control/simavr_cycles.c.  Three things are checked:

- bit-exactness: the AVR build (inline-asm multiplies, firmware/logic/mul16.h)
  emits exactly the same results as the host build (plain C, which the
  sanitizer tests in tests/firmware/unit/ verify against real-valued references) on the
  same workload (tests/firmware/avr/control/vectors.h);
- the tick path has no division and no floating point: the call graph from
  every tick-path function, read from the disassembly, reaches no such
  library routine (control_tick reaches no library routine at all);
- cycles: the control law within its budget of 300 cycles.  The cycle counts
  of all tick-path functions are written to build/bench/cycles.txt (and are
  quoted in docs/control.md).
"""

import subprocess

import pytest

from avr_callgraph import FORBIDDEN, call_graph, reachable
from repo_paths import ROOT, make

OUT = ROOT / "build" / "bench"
# the workload tests/tests.mk builds both sides with (CTRL_VEC): VEC_LAW, VEC_TICKS
VEC_LAW, VEC_TICKS = 3000, 2000

# PORTG markers around each measured call in bench_control.c
REGIONS = {
    10: "control_law (call, from volatile inputs)",
    20: "control_tick (2 rate filters + law + motor sign)",
    70: "friction_step (all three terms, in the band, inline)",
    80: "observer_step (inline, -Os)",
    90: "control_tick with the observer on",
    60: "rate_update (one filter, out of line)",
    30: "tilt_phi + gimbal_alpha",
    40: "supervisor_step (balancing, healthy)",
    50: "flywheel_tick (worst phase of 64 ticks)",
}
LAW_BUDGET = 300

TICK_ROOTS = ["control_tick", "observer_call", "control_law", "rate_update", "supervisor_step",
              "flywheel_tick", "tilt_phi", "gimbal_alpha", "tilt_index"]

@pytest.fixture(scope="module")
def bench():
    # tests/tests.mk: the AVR build with the firmware's flags (-fno-lto: each module a
    # separate function, so each can be timed and its call graph read), the host build
    # under the sanitizers, and the simavr runner that counts the cycles.
    elf, harness, host = make(*("build/bench/" + p for p in ("bench_control.elf", "simavr_cycles",
                                                               "vectors_host")))
    run = subprocess.run([str(harness), str(elf)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, "the bench did not reach its end marker:\n" + run.stderr[-2000:]
    hostrun = subprocess.run([str(host)], capture_output=True, text=True, timeout=120, check=True)
    return {"elf": elf, "avr": run.stdout, "host": hostrun.stdout}


def test_avr_results_are_bit_identical_to_host(bench):
    avr = [l for l in bench["avr"].splitlines() if l.startswith("D ")]
    host = bench["host"].splitlines()
    assert len(host) == 2 * (2 * VEC_LAW + 4 * VEC_TICKS + 2 * VEC_TICKS + 2 * VEC_TICKS + 3 * VEC_TICKS
                             + 5 * VEC_TICKS + VEC_TICKS + 2 * (4 * VEC_TICKS // 16))
    assert len(avr) == len(host), "AVR emitted %d bytes, host %d" % (len(avr), len(host))
    first = next((i for i, (a, h) in enumerate(zip(avr, host)) if a != h), None)
    assert first is None, "first difference at byte %d: avr %s, host %s" % (first, avr[first], host[first])


def cycles(bench):
    marks = [tuple(map(int, l.split()[1:])) for l in bench["avr"].splitlines() if l.startswith("M ")]
    overhead = marks[1][1] - marks[0][1]          # MARK(0); MARK(1)
    check = marks[3][1] - marks[2][1] - overhead   # 100 cycles of delay
    res = {}
    for (m0, c0), (m1, c1) in zip(marks, marks[1:]):
        if m1 == m0 + 1 and m0 in REGIONS:
            res.setdefault(m0, []).append(c1 - c0 - overhead)
    return check, res


def test_cycles(bench):
    check, res = cycles(bench)
    assert check in (100, 101), "the harness does not count cycles right (%d for 100)" % check
    lines = ["%-52s max %4d  min %4d  (%d calls)" % (REGIONS[k], max(v), min(v), len(v))
             for k, v in sorted(res.items())]
    (OUT / "cycles.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    assert set(res) == set(REGIONS)
    assert max(res[10]) <= LAW_BUDGET, "control law: %d cycles > %d" % (max(res[10]), LAW_BUDGET)


def test_tick_path_has_no_division_or_float(bench):
    graph = call_graph(bench["elf"])
    for root in TICK_ROOTS:
        assert root in graph, "%s not in the bench ELF" % root
        bad = sorted(f for f in reachable(graph, root) if FORBIDDEN.search(f))
        assert not bad, "%s reaches %s" % (root, bad)
    # (the friction compensation is inlined into it: friction.h; the observer's step is
    # one call, out of line so that the tick without it keeps no frame: control.c)
    assert reachable(graph, "control_tick") == {"observer_call"}, \
        "control_tick calls %s" % sorted(reachable(graph, "control_tick"))
    assert reachable(graph, "observer_call") == set(), \
        "observer_call calls %s" % sorted(reachable(graph, "observer_call"))
    # the checker itself: the configuration code does divide
    assert any(FORBIDDEN.search(f) for f in reachable(graph, "flywheel_configure"))
