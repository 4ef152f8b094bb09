"""The tachometer's sensor noise (scenario [noise] tach_pulses, pushes.TachJitter): each
edge displaced by its own uniform draw within +- tach_pulses of a pulse, a function of
the seed and the edge only.  The mapping itself (monotone, each edge where its draw puts
it, the count up to any point within one of the true count, no edges at rest), the scenario
key's checks, and runs: off (the default) is the run it always was, bit for bit; on, the
same seed gives the same run, another seed another, and the firmware's measured speed
moves by at most a count of its window."""

import math

import numpy as np
import pytest

from gyrocart.errors import InputFileError
from gyrocart.hil import scenario as S
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.pushes import Noise, TachJitter
from gyrocart.hil.runner import Runner

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

A = 0.1                      # pulses


def pulses_of(j, u):
    """The pulses counted up to each position of u (rising edges: floor(position))."""
    return np.floor(np.array([j.position(x) for x in u])).astype(np.int64)


def test_each_edge_lies_where_its_draw_puts_it():
    j = TachJitter(7, A)
    es = np.array([j.edge(k) for k in range(-5000, 5000)])
    assert np.all(np.abs(es) <= 2 * A)                    # within +-A pulses (2A half pulses)
    assert es.max() > 1.9 * A and es.min() < -1.9 * A     # and uses the width: uniform
    assert abs(es.mean()) < 0.01 and abs(es.std() - 2 * A / math.sqrt(3)) < 0.01
    for k in range(-40, 40):
        at = 0.5 * (k + j.edge(k))                        # edge k, in pulses
        assert math.floor(2 * j.position(at + 1e-9)) == k
        assert math.floor(2 * j.position(at - 1e-9)) == k - 1


def test_position_is_monotone_and_counts_stay_within_one():
    j = TachJitter(3, A)
    u = np.linspace(-30.0, 30.0, 60001)
    p = np.array([j.position(x) for x in u])
    assert np.all(np.diff(p) > 0)
    assert np.max(np.abs(p - u)) <= A + 1e-12
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-30, 30, 2000), rng.uniform(-30, 30, 2000)
    # the count up to any point within one of the true count, over a window within two
    assert np.all(np.abs(pulses_of(j, a) - np.floor(a)) <= 1)
    true = np.floor(b) - np.floor(a)
    got = pulses_of(j, b) - pulses_of(j, a)
    assert np.all(np.abs(got - true) <= 2) and np.any(got != true)


def test_deterministic_per_seed_and_at_rest_no_edges():
    u = np.linspace(0.0, 50.0, 5001)
    assert [TachJitter(5, A).position(x) for x in u] == [TachJitter(5, A).position(x) for x in u]
    assert [TachJitter(5, A).position(x) for x in u] != [TachJitter(6, A).position(x) for x in u]
    j = TachJitter(5, A)
    assert len({j.position(12.3456) for _ in range(100)}) == 1      # a wheel at rest stays put
    # zero: no jitter at all, the points untouched
    pts = [(8000, 1.23), (16000, 4.56)]
    assert Noise(5, 0.0, 0.0, 0.0).apply_tach(pts) is pts
    assert Noise(5, 0.0, 0.0).tach is None


def test_the_encoders_draws_are_not_disturbed():
    """The tach's jitter takes no draws from the encoders' generator."""
    a, b = Noise(9, 0.4, 0.4), Noise(9, 0.4, 0.4, A)
    b.apply_tach([(8000, 3.3)])
    pa = a.apply([(0, 1.0)], [(0, 2.0)])
    pb = b.apply([(0, 1.0)], [(0, 2.0)])
    assert pa == pb


GOOD = """
name = "t"
duration = 1.0
[initial]
phi_deg = 2.0
alpha_deg = 25.0
"""


@pytest.mark.parametrize("value,words", [("0.25", "must be below 0.25"), ("-0.1", "must not be negative"),
                                         ("\"a lot\"", "must be a number")])
def test_bad_tach_pulses_is_one_line(tmp_path, fw_elf, value, words):
    p = tmp_path / "bad.toml"
    p.write_text(GOOD + "[noise]\ntach_pulses = %s\n" % value)
    with pytest.raises(InputFileError) as e:
        S.load_scenario(str(p), None, load_table(fw_elf))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(p) + ": noise.tach_pulses: ") and words in msg, msg


def test_default_is_off(tmp_path, fw_elf):
    p = tmp_path / "s.toml"
    p.write_text(GOOD)
    assert S.load_scenario(str(p), None, load_table(fw_elf)).noise["tach_pulses"] == 0.0


# ---- runs: the balance with the flywheel at speed, 0.4 s ----

@pytest.fixture(scope="module")
def scn(root):
    return S.load_scenario("balance", str(root)).with_(duration=0.4)


def run(scn, elf, binary):
    r = Runner(scn, elf, binary=binary)
    res = r.run()
    return res, r.engine


def rpm(res):
    return np.array([float(t.wheel_rpm) for _, t in res.telemetry])


def same(a, b):
    assert a.rows.keys() == b.rows.keys()
    for k in a.rows:
        assert a.rows[k].tobytes() == b.rows[k].tobytes(), k
    assert a.uart_out == b.uart_out and a.events == b.events


def test_off_is_the_run_it_was_and_on_is_deterministic(scn, hil_elf, hil_binary):
    base, eng = run(scn, hil_elf, hil_binary)
    # the shipped scenarios give no tach_pulses; given as 0 it is the same run, the loop in C
    zero, eng0 = run(scn.with_(noise=dict(scn.noise, tach_pulses=0.0)), hil_elf, hil_binary)
    same(base, zero)
    assert eng is None or eng0.steps == eng.steps
    noisy = scn.with_(noise=dict(scn.noise, tach_pulses=A))
    a, _ = run(noisy, hil_elf, hil_binary)
    b, _ = run(noisy, hil_elf, hil_binary)
    same(a, b)
    c, _ = run(noisy.with_(seed=noisy.seed + 1), hil_elf, hil_binary)
    r0, ra, rc = rpm(base), rpm(a), rpm(c)
    assert len(r0) == len(ra) == len(rc) > 20
    assert np.any(ra != r0) and np.any(ra != rc)
    # the firmware's window count is off by at most one edge (9.4 rpm at 100 pulses/rev),
    # and the speed loop's answer to it moves the wheel by much less than a count
    assert np.max(np.abs(ra - r0)) <= 10.0, np.abs(ra - r0).max()
