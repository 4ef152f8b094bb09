"""Campaigns run for real: a LocalCluster of two workers running the firmware (HIL), a
failed run replayed alone by `gyrocart sim`, an interrupted campaign resumed, and the
success rate over a distribution with an unstable region (the checks can fail)."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from gyrocart import cli
from gyrocart.campaign import cluster, runs, spec, store
from gyrocart.hil.fwparams import load_table
from gyrocart.model import linear
from gyrocart.model.cart import load_cart
from repo_paths import FW_ELF, ROOT

# the default balance, shorter: 4 s after release, settled within 3 s; without the |phi|
# and rest limits, which near the stability limit fail stable carts too (the test is
# about where the cart can be held at all)
SHORT = open(ROOT / "hil" / "scenarios" / "balance.toml").read() \
    .replace("duration = 10.0", "duration = 4.0").replace("settle_within_s = 5.0", "settle_within_s = 3.0") \
    .replace("max_phi_deg = 6.0", "").replace("rest_after_s = 3.0", "")
# the body's centre of mass from low to beyond the height the gains can hold (about
# 0.16 m: the linear closed loop is unstable above it)
D1 = '[cart]\n"body.d1" = { dist = "uniform", low = 0.05, high = 0.35 }\n'
GAINS = dict(K_alpha=-0.31145, C_alpha=0.048773, K_phi=2.90987)     # balance.toml's


def write(tmp_path, runs_, seed, extra=""):
    (tmp_path / "short.toml").write_text(SHORT)
    p = tmp_path / "c.toml"
    p.write_text('name = "d1"\nscenario = "short.toml"\nruns = %d\nseed = %d\n%s%s' % (runs_, seed, D1, extra))
    return p


CLEAR_D1 = 0.12     # m: below it the default balance holds the cart with a margin


def stable(d1):
    return bool(linear.is_stable(load_cart().with_(d1=d1), **GAINS))


def expected(d1):
    """"fail" where the linear loop is unstable, "pass" well inside the stable region;
    None between (0.12 .. 0.16 m), where the 25 deg release may swing the gimbal past
    alpha_limit although the linear loop is stable."""
    d1 = float(d1)
    return "fail" if not stable(d1) else ("pass" if d1 <= CLEAR_D1 else None)


@pytest.fixture(scope="module")
def hil_campaign(tmp_path_factory):
    """Four HIL runs on a two-worker LocalCluster (seed 3: three stable carts, one not)."""
    d = tmp_path_factory.mktemp("hil")
    path = write(d, 4, 3)
    out = d / "out"
    status = cli.main(["campaign", str(path), "--workers", "2", "--out", str(out)])
    assert status == 0
    rows = store.read_rows(str(out / store.TABLE))
    return path, out, rows


def test_a_two_worker_local_cluster_runs_every_sample(hil_campaign):
    path, out, rows = hil_campaign
    assert sorted(int(r["index"]) for r in rows) == [0, 1, 2, 3]
    assert len({r["worker"] for r in rows}) == 2            # both workers ran some
    assert all(r["outcome"] in ("pass", "fail") for r in rows), [r["note"] for r in rows]
    for f in ("summary.txt", "summary.json", "success_vs_params.png", "campaign.json"):
        assert (out / f).is_file()
    # each run is its seed's: the same run made here, outside the cluster, is the same row
    table = load_table(FW_ELF)
    camp = spec.load_campaign(str(path), str(ROOT), table)
    r = rows[0]
    again = runs.execute(cluster.job(camp, "hil", int(r["index"]), str(ROOT), str(FW_ELF)))
    for k in ("seed", "cart.body.d1", "outcome", "final_state", "settle_time_s", "max_phi_deg",
              "max_alpha_deg", "residual_deg"):
        assert store._cell(again[k]) == r[k] or str(store._cell(again[k])) == r[k], k


def test_the_success_rate_over_an_unstable_region_is_below_one(hil_campaign):
    path, out, rows = hil_campaign
    s = json.loads((out / "summary.json").read_text())
    assert 0 < s["passed"] < s["counted"] == 4
    assert s["success_rate"] < 1.0 and s["wilson95"][1] < 1.0
    # and the failures are where the cart is unstable, the passes where it is clearly stable
    assert all(expected(r["cart.body.d1"]) for r in rows)
    for r in rows:
        assert r["outcome"] == expected(r["cart.body.d1"]), r


def test_a_failed_run_replays_alone_with_its_outcome(hil_campaign, capsys):
    path, out, rows = hil_campaign
    failed = [r for r in rows if r["outcome"] == "fail"]
    assert failed
    r = failed[0]
    text = (out / "summary.txt").read_text()
    cmd = [l for l in text.splitlines() if l.strip().startswith("run %s: gyrocart sim" % r["index"])]
    assert cmd, text
    argv = cmd[0].split("gyrocart ", 1)[1].split()
    capsys.readouterr()
    status = cli.main(argv + ["--json"])
    got = json.loads(capsys.readouterr().out)
    assert status == 5                              # the criteria fail again
    assert sorted(c["name"] for c in got["criteria"] if not c["passed"]) == sorted(r["failed"].split(";"))
    assert got["final_state"] == r["final_state"]
    assert repr(got["max_abs_phi_deg"]) == r["max_phi_deg"]
    assert repr(got["max_abs_alpha_deg"]) == r["max_alpha_deg"]


def test_model_only_fails_where_the_cart_is_unstable(tmp_path, capsys):
    table = load_table(FW_ELF)
    path = write(tmp_path, 12, 5)
    camp = spec.load_campaign(str(path), str(ROOT), table)
    rows = [runs.execute(cluster.job(camp, "model", i, str(ROOT), str(FW_ELF))) for i in range(camp.runs)]
    outcomes = [(r["outcome"], expected(r["cart.body.d1"])) for r in rows]
    assert ("fail", "fail") in outcomes and ("pass", "pass") in outcomes
    assert all(o == want for o, want in outcomes if want), outcomes
    # --only N: that run alone, the same outcome (status 5 for a failed one)
    for want in ("fail", "pass"):
        r = [r for r in rows if r["outcome"] == want][0]
        capsys.readouterr()
        status = cli.main(["campaign", str(path), "--model-only", "--only", str(r["index"])])
        out = capsys.readouterr().out
        assert status == (5 if want == "fail" else 0)
        assert "max_phi_deg                  %r" % r["max_phi_deg"] in out


def test_an_interrupted_campaign_resumes_without_repeating_a_run(tmp_path):
    path = write(tmp_path, 10, 7)
    out = tmp_path / "out"
    table_path = out / store.TABLE
    p = subprocess.Popen([sys.executable, "-m", "gyrocart", "campaign", str(path), "--model-only",
                          "--workers", "1", "--out", str(out)], cwd=str(tmp_path),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.time()
    while time.time() - t0 < 120:
        if table_path.exists() and len(store.read_rows(str(table_path))) >= 2:
            break
        time.sleep(0.05)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130, err.decode()[-2000:]
    before = {r["index"]: r for r in store.read_rows(str(table_path))}
    assert 2 <= len(before) < 10
    assert cli.main(["campaign", str(path), "--model-only", "--workers", "1", "--out", str(out)]) == 2
    assert cli.main(["campaign", str(path), "--model-only", "--workers", "1", "--out", str(out),
                     "--resume"]) == 0
    after = store.read_rows(str(table_path))
    assert sorted(int(r["index"]) for r in after) == list(range(10))      # each once
    by = {r["index"]: r for r in after}
    for i, r in before.items():
        assert by[i] == r                        # kept as it was: not run again (same worker, wall time)
    new_workers = {by[i]["worker"] for i in by if i not in before}
    assert new_workers and not new_workers & {r["worker"] for r in before.values()}


def test_model_runs_carry_the_compensation_and_its_rest_criteria():
    """The default balance (the firmware's 0.2 N m dither) comes to rest in a model run;
    the same with no compensation keeps its stick-slip cycle: both scenarios' criteria, the
    rest and the cycle, are answered by the model as by the HIL."""
    from gyrocart.campaign import modelrun
    from gyrocart.hil.scenario import load_scenario
    table = load_table(FW_ELF)
    got = {}
    for name in ("balance", "balance_nocomp"):
        scn = load_scenario(str(ROOT / "hil" / "scenarios" / (name + ".toml")), str(ROOT), table)
        got[name] = {c[0]: c[1] for c in runs.model_criteria(scn, modelrun.run(scn, table))}
    assert got["balance"] == dict(final_state=True, settle_within_s=True, max_phi_deg=True, rest=True)
    assert got["balance_nocomp"] == dict(final_state=True, settle_within_s=True, max_phi_deg=True,
                                         cycle_phi_deg=True)
