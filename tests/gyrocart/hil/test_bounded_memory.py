"""Bounded memory: a paced session of any length keeps a ring of its latest rows in
memory and streams every row to disk (recorder.Recorder, Runner(keep_rows=,
stream_csv=)).  Measured with tracemalloc over many rows, not with a timed run."""

import math
import tracemalloc

import numpy as np
import pytest

from gyrocart.hil import outputs
from gyrocart.hil.recorder import COLUMNS, Recorder
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario

from hilsim_fixtures import *  # noqa: F401,F403  (fixtures)


def row(i):
    """A row as the runner records it (floats, bools, ints in COLUMNS order)."""
    x = i * 1e-3
    return (x, math.sin(x), math.sin(x) * 0.9, math.cos(x), 0.1 * x, -0.2 * x, 5000.0 + x,
            0.25 * math.sin(x), False, 0.5, i % 7 == 0, 0.0, 3, i // 3, -i // 5, i // 3, -i // 5,
            i, bool(i & 64))


def growth(rec, first, more):
    """Bytes allocated (and still held) while recording `more` rows after `first` rows."""
    for i in range(first):
        rec.add(row(i))
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        for i in range(first, first + more):
            rec.add(row(i))
        return tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()


def test_a_ring_of_rows_does_not_grow_while_the_session_goes_on(tmp_path):
    # 40 simulated seconds of rows after the ring has filled: an hour is the same.  What
    # it holds besides the ring is one chunk of rows waiting for conversion (< 1 MB).
    ring = Recorder(keep=2000, stream=str(tmp_path / "rows.csv"))
    grown = growth(ring, 2000, 40_000)
    ring.close()
    assert grown < 1_000_000, grown
    # the measurement sees growth where there is some: keeping every row (as a session
    # did before) grows by hundreds of bytes a row (22 MB here)
    assert growth(Recorder(), 2000, 40_000) > 300 * 40_000
    # and every row is on disk
    with open(tmp_path / "rows.csv") as f:
        assert sum(1 for _ in f) == 1 + 42_000


def test_the_ring_keeps_the_latest_rows_in_order():
    full = Recorder()
    for i in range(5000):
        full.add(row(i))
    F = full.rows()
    for keep, n in ((5, 12), (3000, 2500), (3000, 5000), (1500, 5000)):
        rec = Recorder(keep=keep)
        for i in range(n):
            rec.add(row(i))
        R = rec.rows()
        assert list(R["fw_tick"]) == list(range(max(0, n - keep), n))
        for c in COLUMNS:
            assert R[c].dtype == F[c].dtype, c
            assert R[c].tobytes() == F[c][max(0, n - keep):n].tobytes(), c
    with pytest.raises(ValueError):
        Recorder(keep=0)


@pytest.fixture(scope="module")
def short(root, plant_model):
    return load_scenario("balance", str(root)).with_(duration=0.3)


def test_a_run_with_a_tiny_ring_streams_the_same_rows(short, hil_elf, hil_binary, tmp_path):
    full = Runner(short, hil_elf, binary=hil_binary).run()
    outputs.write_csv(full, tmp_path / "full.csv")
    ring = Runner(short, hil_elf, binary=hil_binary, keep_rows=50,
                  stream_csv=str(tmp_path / "streamed.csv")).run()
    n = len(full.rows["t"])
    assert n > 1000 and ring.rows_total == full.rows_total == n
    assert len(ring.rows["t"]) == 50
    # the file streamed during the run is the CSV of the whole run, byte for byte
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "full.csv").read_bytes()
    for c in COLUMNS:
        assert ring.rows[c].dtype == full.rows[c].dtype, c
        assert np.array_equal(ring.rows[c], full.rows[c][-50:]), c
    assert ring.events == full.events
