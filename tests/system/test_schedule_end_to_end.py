"""`gyrocart design --schedule ... --push` and `gyrocart params` (schedule part) end to
end against the simulated cart (`gyrocart sim --pty`: the shipped firmware in simavr),
as tests/gyrocart/tool does: one sim for the module, commands run in-process through a real pty.
"""

import os

import pytest

from gyrocart import cli
from sim_pty import js, port_args, running_sim

from repo_paths import ROOT
CART = os.path.join(ROOT, "host", "gyrocart", "data", "scaled-cart.toml")


@pytest.fixture(scope="module")
def sim_port(tmp_path_factory):
    with running_sim(tmp_path_factory.mktemp("sim"), 4) as port:
        yield port


@pytest.fixture
def g(sim_port, capsys, monkeypatch):
    monkeypatch.delenv("GYROCART_PORT", raising=False)

    def run(*argv):
        capsys.readouterr()
        status = cli.main(port_args(sim_port) + [str(a) for a in argv])
        out, err = capsys.readouterr()
        return status, out, err
    return run


def test_default_table_is_one_point(g):
    s = js(g, "params", "--schedule", "--cart", CART)
    assert len(s["points"]) == 1 and s["arming_rpm"] == 4000 and s["wheel_sag"] == 100
    p = s["points"][0]
    assert p["firmware"]["k_alpha"] == -529 / 4096 and p["si"]["K_alpha"] == pytest.approx(-0.31145, rel=2e-3)


def test_design_schedule_push_and_read_back(g):
    r = js(g, "design", "--schedule", "--cart", CART, "--push", "--step-rpm", "10")
    assert r["pushed"] and r["check"]["ok"]
    assert [p["rpm"] for p in r["points"]] == [2000, 5000]
    assert r["raw"]["sched_n"] == 2 and r["raw"]["wheel_arm"] == 2000 and r["raw"]["sched1_rpm"] == 5000
    assert r["raw"]["wheel_rpm"] == 5000                     # the cart file's speed, in the same set
    # the sag allowed keeps the cart above where point 0's held gains turn unstable
    assert 0 < r["wheel_sag"] and 2000 - r["wheel_sag"] > r["hold_stable_down_to_rpm"]
    got = {k: v for k, v in js(g, "get", *r["raw"]).items()}
    tbl = {row["name"]: row for row in js(g, "params")}
    for name, raw in r["raw"].items():
        assert got[name] * 2 ** tbl[name]["q"] == raw, name
    s = js(g, "params", "--schedule", "--cart", CART)
    assert [p["rpm"] for p in s["points"]] == [2000, 5000] and s["wheel_sag"] == r["wheel_sag"]
    for mine, theirs in zip(r["points"], s["points"]):
        assert mine["firmware"] == theirs["firmware"]
        for k, v in mine["si"].items():
            assert theirs["si"][k] == pytest.approx(v, rel=1e-9, abs=1e-12)
    status, out, _ = g("params", "--cart", CART)
    assert status == 0 and "gain schedule: 2 points" in out and "K_alpha N m/rad" in out


def test_bad_tables_are_refused_whole(g):
    before = js(g, "params", "--schedule")
    # point 1 below point 0: the firmware refuses the set, nothing changes
    status, _, err = g("set", "sched1_rpm=1000", "k_alpha=0")
    assert status != 0 and "E_BAD_VALUE" in err
    assert js(g, "params", "--schedule") == before
    # a sag into the unstable range: refused by the tool before anything is sent
    status, _, err = g("design", "--schedule", "--cart", CART, "--push", "--wheel-sag", "1500", "--step-rpm", "20")
    assert status == 2 and "unstable" in err
    # a requirement no table of one point meets: exit 21, not pushed
    status, _, err = g("design", "--schedule", "--cart", CART, "--push", "--points", "1", "--max-points", "1",
                       "--step-rpm", "50")
    assert status == 21 and "not pushed" in err
    assert js(g, "params", "--schedule") == before


def test_backup_of_a_schedule_restores_onto_the_defaults(g, tmp_path):
    """More than 31 parameters go in several PARAM_SETs; the table is checked at each,
    so the schedule's parameters must travel together (device/client.py schedule_first)."""
    want = js(g, "params", "--schedule")
    assert len(want["points"]) == 2           # the schedule pushed above
    path = tmp_path / "b.toml"
    status, _, err = g("backup", str(path))
    assert status == 0, err
    status, _, err = g("defaults")
    assert status == 0, err
    assert len(js(g, "params", "--schedule")["points"]) == 1
    status, _, err = g("restore", str(path))
    assert status == 0, err
    assert js(g, "params", "--schedule") == want


def test_step_refused_unless_balancing(g):
    """A cart that is not balancing: `step` refuses instead of stepping nothing."""
    status, _, err = g("step", "--m2", "50", "--no-plot")
    assert status == 16 and "needs a balancing cart" in err and len(err.strip().splitlines()) == 1, err
    assert js(g, "get", "m2") == {"m2": 0}


def test_step_is_modelled_with_the_gains_held_at_the_measured_speed(g):
    """`step` predicts with the gains the firmware holds at the measured flywheel
    speed (interpolated on the table pushed above), not point 0's."""
    table = js(g, "params", "--schedule")["points"]
    assert [p["rpm"] for p in table] == [2000, 5000]
    assert js(g, "arm")["state_name"] == "BALANCING"
    import time
    deadline = time.monotonic() + 30                  # the flywheel ramps on to wheel_rpm (5000)
    while js(g, "status", "--once")["wheel_rpm"] < 4900:
        assert time.monotonic() < deadline
        time.sleep(0.2)
    r = js(g, "step", "--m2", "50", "--pre", "0.5", "--duration", "3", "--cart", CART, "--no-plot")
    # the model's response is the cart's size, not thousands of degrees
    assert 0.05 < r["model_phi_peak_deg"] < 5 and r["rms_diff_phi_deg"] < 2, r
    rpm = r["wheel_rpm"]
    (r0, g0), (r1, g1) = [(p["rpm"], p["firmware"]) for p in table]
    f = min(max((rpm - r0) / (r1 - r0), 0.0), 1.0)
    for name in ("k_alpha", "c_alpha", "k_phi", "k_phidot"):
        assert r["fw_gains"][name] == pytest.approx(g0[name] + f * (g1[name] - g0[name]), rel=1e-9, abs=1e-12)
    assert r["fw_gains"]["k_phi"] != g0["k_phi"] and f > 0.9
    assert js(g, "status", "--once")["state_name"] == "BALANCING"
    js(g, "disarm")
    js(g, "disarm")
    assert g("defaults")[0] == 0
