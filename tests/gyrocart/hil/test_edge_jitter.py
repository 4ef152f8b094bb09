"""The sensors' edge jitter (scenario [noise] tilt_edge_counts, gimbal_edge_counts,
tach_edge_pulses; pushes.EdgeJitter): each edge displaced by its own uniform draw within
+- the width, a function of the seed, the sensor and the edge only.  The mapping itself
(monotone, each edge where its draw puts it, the count up to any point within one of the
true count, no edges at rest), the scenario keys' checks, and runs: off (the default) is
the run it always was, bit for bit; on, the same seed gives the same run, another seed
another, the firmware's measured wheel speed moves by at most a count of its window and
its encoder counts by at most one."""

import math

import numpy as np
import pytest

from gyrocart.errors import InputFileError
from gyrocart.hil import scenario as S
from gyrocart.hil.fwparams import load_table
from gyrocart.hil.pushes import SALT_GIMBAL, SALT_TACH, SALT_TILT, EdgeJitter, Noise
from gyrocart.hil.runner import Runner

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)

A = 0.1                      # pulses of the tachometer
Q = 0.4                      # counts of an encoder
SENSORS = [(A, 2), (Q, 1)]   # (width, edges per unit)


def counted(j, u):
    """The whole units (pulses, counts) counted up to each position of u: floor(position)."""
    return np.floor(np.array([j.position(x) for x in u])).astype(np.int64)


@pytest.mark.parametrize("w,per", SENSORS)
def test_each_edge_lies_where_its_draw_puts_it(w, per):
    j = EdgeJitter(7, w, per)
    es = np.array([j.edge(k) for k in range(-5000, 5000)]) / per        # in the unit
    assert np.all(np.abs(es) <= w)
    assert es.max() > 0.95 * w and es.min() < -0.95 * w                  # and uses the width: uniform
    assert abs(es.mean()) < 0.01 and abs(es.std() - w / math.sqrt(3)) < 0.01
    for k in range(-40, 40):
        at = (k + j.edge(k)) / per                                       # edge k, in the unit
        assert math.floor(per * j.position(at + 1e-9)) == k
        assert math.floor(per * j.position(at - 1e-9)) == k - 1


@pytest.mark.parametrize("w,per", SENSORS)
def test_position_is_monotone_and_counts_stay_within_one(w, per):
    j = EdgeJitter(3, w, per)
    u = np.linspace(-30.0, 30.0, 60001)
    p = np.array([j.position(x) for x in u])
    assert np.all(np.diff(p) > 0)
    assert np.max(np.abs(p - u)) <= w + 1e-12
    rng = np.random.default_rng(0)
    a, b = rng.uniform(-30, 30, 2000), rng.uniform(-30, 30, 2000)
    # the count up to any point within one of the true count, over a window within two
    assert np.all(np.abs(counted(j, a) - np.floor(a)) <= 1)
    true = np.floor(b) - np.floor(a)
    got = counted(j, b) - counted(j, a)
    assert np.all(np.abs(got - true) <= 2) and np.any(got != true)


def test_deterministic_per_seed_and_sensor_and_at_rest_no_edges():
    u = np.linspace(0.0, 50.0, 5001)

    def path(seed, salt=SALT_TACH):
        j = EdgeJitter(seed, A, 2, salt)
        return [j.position(x) for x in u]
    assert path(5) == path(5)
    assert path(5) != path(6)
    assert path(5, SALT_TILT) != path(5, SALT_GIMBAL)
    j = EdgeJitter(5, A, 2)
    assert len({j.position(12.3456) for _ in range(100)}) == 1      # a wheel at rest stays put
    # zero: no jitter at all, the points untouched
    pts = [(8000, 1.23), (16000, 4.56)]
    n = Noise(5, 0.0, 0.0)
    assert not n.edges_on and n.apply_edges(pts, pts, pts) == (pts, pts, pts)
    with pytest.raises(ValueError):
        EdgeJitter(5, 0.25, 2)
    with pytest.raises(ValueError):
        EdgeJitter(5, 0.5, 1)


def test_the_gaussian_draws_are_not_disturbed():
    """The edges' jitter takes no draws from the encoders' Gaussian generator."""
    a, b = Noise(9, 0.4, 0.4), Noise(9, 0.4, 0.4, Q, Q, A)
    b.apply_edges([(8000, 3.3)], [(8000, 3.3)], [(8000, 3.3)])
    assert a.apply([(0, 1.0)], [(0, 2.0)]) == b.apply([(0, 1.0)], [(0, 2.0)])


GOOD = """
name = "t"
duration = 1.0
[initial]
phi_deg = 2.0
alpha_deg = 25.0
"""


@pytest.mark.parametrize("key,value,words", [
    ("tach_edge_pulses", "0.25", "must be below 0.25"), ("tach_edge_pulses", "-0.1", "must not be negative"),
    ("gimbal_edge_counts", "0.5", "must be below 0.5"), ("tilt_edge_counts", "\"a lot\"", "must be a number")])
def test_bad_edge_jitter_is_one_line(tmp_path, fw_elf, key, value, words):
    p = tmp_path / "bad.toml"
    p.write_text(GOOD + "[noise]\n%s = %s\n" % (key, value))
    with pytest.raises(InputFileError) as e:
        S.load_scenario(str(p), None, load_table(fw_elf))
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(str(p) + ": noise.%s: " % key) and words in msg, msg


def test_default_is_off(tmp_path, fw_elf):
    p = tmp_path / "s.toml"
    p.write_text(GOOD)
    noise = S.load_scenario(str(p), None, load_table(fw_elf)).noise
    assert noise["tach_edge_pulses"] == noise["tilt_edge_counts"] == noise["gimbal_edge_counts"] == 0.0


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


OFF = {"tach_edge_pulses": 0.0, "tilt_edge_counts": 0.0, "gimbal_edge_counts": 0.0}


def test_off_is_the_run_it_was_and_on_is_deterministic(scn, hil_elf, hil_binary):
    base, eng = run(scn.with_(noise={k: scn.noise[k] for k in ("tilt_counts", "gimbal_counts")}),
                    hil_elf, hil_binary)
    # a scenario that does not name the edge keys is the same run as one that gives 0, the loop in C
    zero, eng0 = run(scn.with_(noise=dict(scn.noise, **OFF)), hil_elf, hil_binary)
    same(base, zero)
    assert eng is None or (eng.steps > 0 and eng0.steps == eng.steps)
    noisy = scn.with_(noise=dict(scn.noise, tach_edge_pulses=A))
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


def test_encoder_edges_move_the_counts_by_at_most_one(scn, hil_elf, hil_binary):
    """The tilt and gimbal with edge jitter: what the encoders put out (the recorded
    counts) is the true position's count within one, and differs from it somewhere."""
    from gyrocart.hil.coupling import Encoders
    r, _ = run(scn.with_(noise=dict(scn.noise, tilt_edge_counts=Q, gimbal_edge_counts=Q)), hil_elf, hil_binary)
    R = r.rows
    enc = Encoders(scn.make_cart())
    for col, true in (("tilt_count", np.floor(R["tilt"] * enc.k_tilt + enc.tilt_offset * enc.k_tilt)),
                      ("gimbal_count", np.floor((R["alpha"] + enc.gimbal_offset) * enc.k_gimbal))):
        d = R[col] - true
        assert np.all(np.abs(d) <= 1) and np.any(d != 0), col
