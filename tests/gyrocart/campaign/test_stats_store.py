"""The summary's numbers (Wilson interval, sensitivity ranking) and the result table's
handling of an interrupted write."""

import numpy as np
import pytest

from gyrocart.campaign import stats, store
from gyrocart.errors import UsageError


def test_wilson_interval_known_values():
    lo, hi = stats.wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.27753, abs=1e-5)
    lo, hi = stats.wilson(5, 10)
    assert (lo, hi) == (pytest.approx(0.23659, abs=1e-5), pytest.approx(0.76341, abs=1e-5))
    lo, hi = stats.wilson(95, 100)
    assert (lo, hi) == (pytest.approx(0.88820, abs=1e-4), pytest.approx(0.97846, abs=1e-4))


def _rows(n=400, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n):
        a, b, c = rng.normal(), rng.uniform(0, 10), rng.normal()
        # failures depend strongly on b, weakly on a, not at all on c
        fail = b + 0.5 * a + 0.3 * rng.normal() > 7.0
        rows.append(dict(index=i, seed=i, a=a, b=b, c=c, outcome="fail" if fail else "pass",
                         failed="final_state" if fail else "", max_phi_deg=30.0 if fail else 2.0,
                         settle_time_s="" if fail else 1.0, residual_deg="" if fail else 0.4, note=""))
    return rows


def test_sensitivity_ranks_the_parameter_that_decides():
    s = stats.sensitivity(_rows(), ["c", "a", "b"])
    assert [d["param"] for d in s] == ["b", "a", "c"]
    assert s[0]["coef"] > 0 and s[0]["spearman"] > 0.5 and abs(s[2]["coef"]) < 0.5


def test_summary_counts_and_worst_first():
    rows = _rows(100)
    rows.append(dict(rows[0], index=100, outcome="invalid", note="cart.toml: body.m_B: must be positive"))
    s = stats.summarize(rows, ["a", "b", "c"])
    nfail = sum(r["outcome"] == "fail" for r in rows)
    assert s["counted"] == 100 and s["failed"] == nfail and s["invalid"] == 1
    assert s["success_rate"] == (100 - nfail) / 100
    assert all(w["outcome"] == "fail" for w in s["worst"])
    assert "success %d of 100" % (100 - nfail) in stats.format_summary(s, "t")


def test_a_half_written_last_row_is_dropped_and_resume_checks_the_campaign(tmp_path):
    cols = ["index", "seed", "x", "outcome"]
    meta = dict(hash="h1", mode="model", columns=cols)
    s = store.Store(str(tmp_path), cols, meta, resume=False)
    s.add(dict(index=0, seed=5, x=1.5, outcome="pass"))
    s.add(dict(index=1, seed=6, x=2.5, outcome="fail"))
    s.close()
    with open(tmp_path / store.TABLE, "a") as f:
        f.write("2,7,3.")                                # the process died inside this write
    with pytest.raises(UsageError, match="exists: --resume"):
        store.Store(str(tmp_path), cols, meta, resume=False)
    with pytest.raises(UsageError, match="of another campaign"):
        store.Store(str(tmp_path), cols, dict(meta, hash="h2"), resume=True)
    s = store.Store(str(tmp_path), cols, meta, resume=True)
    assert sorted(s.done) == [0, 1]
    s.add(dict(index=2, seed=7, x=3.5, outcome="pass"))
    s.close()
    rows = store.read_rows(str(tmp_path / store.TABLE))
    assert [(r["index"], r["x"]) for r in rows] == [("0", "1.5"), ("1", "2.5"), ("2", "3.5")]
