"""The benchmark's own honesty (bench/): the cycle tracer counts exactly, and a
measurement that cannot be made makes `bench.run` exit non-zero.

The tracer (bench/trace/hil_trace.c, linked into the unmodified HIL harness) runs a
probe program (tick_probe.c) built with two delays inside its timed function: the
ISR's and the function's own cycles must differ by exactly the delay difference, each
tick must be identical (no jitter, no preemption), and the compare matches must come
every 16000 cycles.
"""

import os
import subprocess
import sys

import pytest

from repo_paths import ROOT, make

sys.path.insert(0, str(ROOT))
from bench import build, cycles, elfinfo  # noqa: E402


def probe(delay):
    elf, = make("build/tests/system/bench/tick_probe_%d.elf" % delay)
    return str(elf)


def trace(elf, tmp_path):
    cfg, out = tmp_path / ("%s.cfg" % os.path.basename(elf)), tmp_path / ("%s.txt" % os.path.basename(elf))
    func, size = elfinfo.symbols(elf)["control_tick"]
    cfg.write_text("out %s\nfunc %#x\nlaw %#x %#x\n" % (out, func, func, func + size))
    env = dict(os.environ, GYROCART_TRACE=str(cfg))
    subprocess.run([build.tracer(), "--free-run", "0.05", elf], env=env, check=True,
                   capture_output=True, timeout=60)
    return cycles.parse_trace(str(out))


@pytest.fixture(scope="module")
def traces(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("trace")
    return {d: trace(probe(d), tmp) for d in (100, 400)}


def test_delay_difference_is_counted_exactly(traces):
    (a, _), (b, _) = traces[100], traces[400]
    assert a["own"].size >= 45 and b["own"].size >= 45
    for r in (a, b):
        assert len(set(r["own"])) == 1 and len(set(r["func"])) == 1, "every probe tick is the same"
        assert not r["nested"].any()
    assert int(b["own"][0]) - int(a["own"][0]) == 300
    assert int(b["func"][0]) - int(a["func"][0]) == 300
    assert 0 < int(a["func"][0]) < int(a["own"][0])
    # the law range is control_tick's body, so law = func without the CALL into it
    # (CALL 4 cycles, RCALL 3), burn() included through the law's own call
    assert int(b["law"][0]) - int(a["law"][0]) == 300
    assert int(a["func"][0]) - int(a["law"][0]) in (3, 4)


def test_ticks_follow_the_compare_match_without_jitter(traces):
    r, tail = traces[100]
    assert set((r["match"][1:] - r["match"][:-1]).tolist()) == {16000}
    for reg in ("ocra", "tccr"):
        off = r[reg] - r["match"]
        assert (r[reg] > 0).all() and len(set(off.tolist())) == 1
    assert (r["ocra"] < r["tccr"]).all()
    assert tail["R"] == 0x10FF and 0x100 < tail["S"] < tail["R"]


def test_a_measurement_that_cannot_be_made_exits_nonzero(tmp_path):
    # the footprint needs the stack high-water mark of the cycle run, which is not run here
    p = subprocess.run([sys.executable, "-m", "bench.run", "--only", "footprint",
                        "--json", str(tmp_path / "r.json")], cwd=str(ROOT), capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 1
    assert "FAILED" in p.stdout


def test_tracing_does_not_change_the_run(tmp_path):
    # the tracer only observes: the default scenario gives the same trajectory, bit for bit
    import numpy as np
    from gyrocart.hil.harness import repo_root
    from gyrocart.hil.runner import Runner
    from gyrocart.hil.scenario import load_scenario
    elf = os.path.join(str(ROOT), "firmware", "build", "gyrocart.elf")
    scn = load_scenario("balance", repo_root()).with_(duration=0.3)
    plain = Runner(scn, elf).run()
    cfg = tmp_path / "t.cfg"
    syms = elfinfo.symbols(elf)
    cfg.write_text("out %s\nfunc %#x\n" % (tmp_path / "t.txt", syms[cycles.control_function(syms)][0]))
    os.environ["GYROCART_TRACE"] = str(cfg)
    try:
        traced = Runner(scn, elf, binary=build.tracer()).run()
    finally:
        del os.environ["GYROCART_TRACE"]
    recs, _ = cycles.parse_trace(str(tmp_path / "t.txt"))
    assert recs["own"].size > 1000
    for col in ("phi", "alpha", "gimbal_cmd", "state", "fw_tick"):
        assert np.array_equal(np.asarray(plain.rows[col]), np.asarray(traced.rows[col])), col
    assert bytes(plain.uart_out) == bytes(traced.uart_out)
