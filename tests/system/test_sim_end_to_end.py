"""Every tuner command end to end against the simulated firmware
(`gyrocart sim --pty`: the real firmware image in simavr on the plant model,
its USART on a pseudo-terminal), through pyserial.

One sim process serves the whole module (started once, always terminated,
also when a test fails), run at SPEED x real time.  The tests run in file
order and build on each other like a session at the bench: look, change,
store, design, balance, record, step, stop.  Durations given to the tool
(log, step) are the cart's own time, so they hold at any --speed.

They SKIP only while `gyrocart sim` does not exist in this installation.
"""

import json
import math
import os
import re
import time

import pytest

from sim_pty import js, ok, one_line, port_args, running_sim
from gyrocart.model.cart import load_cart

from repo_paths import ROOT
CART = os.path.join(ROOT, "host", "gyrocart", "data", "scaled-cart.toml")
SPEED = 4.0               # simulated seconds per wall second: the machine keeps up (2 cores)


@pytest.fixture(scope="module")
def sim_port(tmp_path_factory):
    with running_sim(tmp_path_factory.mktemp("sim"), SPEED) as port:
        yield port


@pytest.fixture
def g(gyrocart, sim_port):
    """g(*argv) -> (status, stdout, stderr) of `gyrocart --port SIM *argv`."""
    return lambda *argv: gyrocart(*port_args(sim_port), *argv)


def test_info_and_params(g):
    info = js(g, "info")
    assert info["identity"]["mcu"] == "atmega128" and info["identity"]["control_hz"] == 1000
    assert info["status"]["state_name"] in ("INIT", "SPINUP", "READY")
    text = ok(g, "info")
    assert re.search(r"^state +(INIT|SPINUP|READY), faults none$", text, re.M), text
    rows = json.loads(ok(g, "--json", "params"))
    table = open(os.path.join(ROOT, "firmware", "logic", "param_table.h")).read()
    names = re.findall(r'X\(\s*\w+\s*,\s*"(\w+)"', table)
    assert [r["name"] for r in rows] == names
    tilt = next(r for r in rows if r["name"] == "tilt_cpr")
    assert tilt["value"] == 7200 and tilt["unit"] == "count/rev"
    assert "tilt_cpr" in ok(g, "params")


def test_get_set_atomic_and_checked(g):
    assert ok(g, "get", "duty_max") == "duty_max = 600 duty\n"
    out = ok(g, "set", "duty_max=550", "tilt_trim=3", "k_phidot=0.01")
    assert "k_phidot = 0.015625" in out and "rounded to the step 2^-6" in out
    assert js(g, "get", "duty_max", "tilt_trim") == {"duty_max": 550, "tilt_trim": 3}
    # one value out of range: refused on the host, the other one not applied either
    status, _, err = g("set", "duty_max=500", "tilt_trim=999")
    assert status == 18 and "nothing was sent" in one_line(err)
    status, _, err = g("set", "duty_max=500", "no_such=1")
    assert status == 18 and "unknown parameter" in one_line(err)
    assert js(g, "get", "duty_max", "tilt_trim", "k_phidot") == {
        "duty_max": 550, "tilt_trim": 3, "k_phidot": 0.015625}
    ok(g, "set", "k_phidot=0")


def test_save_load_defaults_backup_restore(g, tmp_path):
    saved = js(g, "save")
    ok(g, "defaults")
    assert js(g, "get", "duty_max", "tilt_trim") == {"duty_max": 600, "tilt_trim": 0}
    assert js(g, "load")["seq"] == saved["seq"]
    assert js(g, "get", "duty_max", "tilt_trim") == {"duty_max": 550, "tilt_trim": 3}
    assert js(g, "info")["status"]["ee_seq"] == saved["seq"]
    f = tmp_path / "before.toml"
    ok(g, "backup", f)
    assert g("backup", f)[0] == 6                      # never overwritten without --force
    ok(g, "defaults")
    ok(g, "restore", f)
    assert js(g, "get", "duty_max", "tilt_trim") == {"duty_max": 550, "tilt_trim": 3}
    text, n = re.subn(r"^(duty_max\s*=\s*)550\b", r"\g<1>900", f.read_text(), flags=re.M)
    assert n == 1
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    ok(g, "set", "duty_max=560")
    status, _, err = g("restore", bad)                  # out of range: nothing applied
    assert status == 19 and "duty_max" in one_line(err)
    assert js(g, "get", "duty_max", "tilt_trim") == {"duty_max": 560, "tilt_trim": 3}
    ok(g, "defaults")


def test_design_lqr_push_gives_the_firmware_default_gains_and_the_designed_compensation(g, tmp_path):
    rows = {r["name"]: r for r in js(g, "params")}

    def raw_default(n):
        return round(rows[n]["default"] * 2 ** rows[n]["q"])

    ok(g, "set", "k_alpha=-0.1", "c_alpha=10", "k_phi=1")       # something else first
    d = js(g, "design", "--cart", CART, "--push")
    assert d["method"].startswith("lqr") and d["stable"] and d["pushed"] and not d["saved"]
    # The firmware's defaults are the same LQR design for the scaled cart (alpha at most
    # 10 deg: the rest against the gearhead's friction), put into firmware units by the
    # firmware's authors (firmware/logic/param_table.h)
    gains = ("k_alpha", "c_alpha", "k_phi", "k_phidot")
    assert {n: d["raw"][n] for n in gains} == {n: raw_default(n) for n in gains}
    # checked at rest on the nonlinear plant with the compensation designed with them: on the
    # shipped cart the observer and the 0.0958 N m dither both rest on every friction, and the
    # rule takes the one with the least RMS gimbal duty, the observer - the firmware's default;
    # the first rung of the alpha weights (10 deg) does at least as well as the firmware's
    # defaults, so design stops there.  Pushed in the same set as the whole compensation - the
    # dither off, the observer's model the cart file's - and the cart file's speeds: only those
    # the cart does not hold already (wheel_sag)
    assert d["check"]["at_rest"] and d["compensation_in_firmware"]
    assert [c["name"] for c in d["compensation_candidates"]] == ["observer 160 Hz", "dither 0.0958 N m"]
    assert d["comparison"]["laddered"] and d["comparison"]["taken"] == 0 and len(d["comparison"]["rungs"]) == 1
    assert d["comparison"]["rungs"][0]["at_least_as_well"] and d["max_alpha_deg"] == 10
    assert d["raw"]["dither"] == 0 and d["raw"]["dither_ticks"] == 10
    assert d["raw"]["obs_hz"] == 160 == raw_default("obs_hz") and raw_default("dither") == 0
    # obs_k5 through the firmware's own gimbal counts (gimbal_gear 1510/256: 11797 per rev,
    # the table's default was converted with the cart file's 11800): 0.03 % apart
    assert abs(d["raw"]["obs_k5"] - raw_default("obs_k5")) <= 0.0005 * raw_default("obs_k5")
    assert d["flywheel"]["changed"] == ["wheel_sag"] and d["raw"]["wheel_sag"] == d["flywheel"]["wheel_sag"]
    got = js(g, "get", *d["raw"])
    assert {n: round(got[n] * 2 ** rows[n]["q"]) for n in d["raw"]} == d["raw"]
    # the exact test on the held gains: all poles in the left half plane
    assert all(re < 0 for re, _ in d["poles"])
    # the observer given instead: pushed as the whole compensation, the dither zeroed in the same set
    do = js(g, "design", "--cart", CART, "--observer-hz", "160", "--push")
    assert do["pushed"] and not do["compensation_designed"] and do["check"]["at_rest"]
    assert (do["raw"]["obs_hz"], do["raw"]["dither"], do["raw"]["obs_max"]) == (160, 0, 2492)
    back = js(g, "get", "obs_hz", "dither", "obs_k5", "obs_cm", "obs_h")
    assert {n: round(back[n] * 2 ** rows[n]["q"]) for n in back} == {n: do["raw"][n] for n in back}
    ok(g, "set", "k_alpha=-0.1", "c_alpha=10", "k_phi=1")
    d = js(g, "design", "--cart", CART, "--push")
    got = js(g, "get", *d["raw"])
    # the old weights without compensation: linearly stable, but they cycle - status 5,
    # nothing sent
    status, out, err = g("--json", "design", "--cart", CART, "--max-alpha", "30", "--dither", "0", "--push")
    d30 = json.loads(out)
    assert status == 5 and "does not come to rest" in one_line(err) and "not pushed" in err
    assert d30["stable"] and d30["check"]["verdict"].startswith("CYCLES") and not d30["pushed"]
    assert js(g, "get", *d["raw"]) == got
    # a cart file at 3500 rpm: the speeds to set come with the gains, by the rule
    slow = tmp_path / "slow.toml"
    text = open(CART).read()
    assert text.count("Omega_rpm = 5000.0") == 1
    slow.write_text(text.replace("Omega_rpm = 5000.0", "Omega_rpm = 3500.0"))
    ds = js(g, "design", "--cart", slow)
    f = ds["flywheel"]
    assert (f["wheel_rpm"], f["wheel_arm"]) == (3500, 2800) and f["firmware_before"]["wheel_rpm"] == 5000
    assert {"wheel_rpm", "wheel_arm"} <= set(f["changed"])
    assert ds["raw"]["wheel_rpm"] == 3500 and ds["raw"]["wheel_arm"] == 2800
    ok(g, "defaults")


def test_design_refuses_unstable_and_out_of_range_without_sending(g):
    before = js(g, "get", "k_alpha", "c_alpha", "k_phi", "k_phidot")
    status, out, err = g("design", "--cart", CART, "--gains", "K_alpha=0.3,C_alpha=0.05,K_phi=1.2",
                         "--push")
    assert status == 21 and "UNSTABLE" in out and "not pushed" in one_line(err)
    status, _, err = g("design", "--cart", CART, "--gains", "K_alpha=-0.2,C_alpha=0.1,K_phi=40",
                       "--push")
    assert status == 18 and "k_phi" in one_line(err)
    status, _, err = g("design", "--cart", CART, "--method", "place", "--push")
    assert status == 2 and "--poles" in one_line(err)
    # three gains cannot reach this set: the text says so, and shows both pole sets; the
    # slow pole they reach (-0.96) leaves the cart cycling: status 5, not "STABLE"
    status, out, _ = g("design", "--cart", CART, "--method", "place", "--poles=-20+25j,-20-25j,-15,-1")
    assert status == 5 and "requested poles: -20+25j" in out and "reached poles:" in out
    assert "CYCLES" in out and "STABLE;" not in out
    assert "MISSED" in out
    assert js(g, "get", "k_alpha", "c_alpha", "k_phi", "k_phidot") == before


def test_spinup_timeout_and_single_arm_while_held(g):
    """Before the first ARM to BALANCING the sim holds the cart upright: the
    spin-up can be watched without the cart lying beyond phi_limit (a fallen
    cart's ARM is refused before the flywheel starts: see below)."""
    assert js(g, "status", "--once")["state_name"] == "INIT"
    # a flywheel that cannot reach wheel_arm: a bounded wait, one line, status 23
    ok(g, "set", "wheel_arm=6000")
    t0 = time.monotonic()
    status, _, err = g("arm", "--wait", "1.5")
    assert status == 23 and "did not reach READY within 1.5 s" in one_line(err), err
    assert time.monotonic() - t0 < 5
    assert js(g, "status", "--once")["state_name"] == "SPINUP"
    status, out, err = g("clear-fault")                 # nothing to clear in SPINUP: a no-op
    assert status == 0 and out.strip() == "clear-fault: SPINUP (unchanged: no fault latched)", err
    d = js(g, "disarm")
    assert (d["before"], d["state_name"]) == ("SPINUP", "INIT")
    d = js(g, "arm", "--no-wait")                      # one ARM: starts the flywheel only
    assert (d["before"], d["state_name"], d["steps"]) == ("INIT", "SPINUP", ["arm"])
    ok(g, "disarm")
    ok(g, "set", "wheel_arm=4000")


def test_arm_spins_up_waits_and_balances(g, tmp_path):
    a = js(g, "arm")
    assert a["state_name"] == "BALANCING" and a["steps"][-1] == "arm"
    assert js(g, "arm")["steps"] == []                  # already balancing: nothing sent
    time.sleep(2.0 / SPEED)                             # 2 s of cart time to settle
    s = json.loads(ok(g, "status", "--once", "--json"))
    assert s["state_name"] == "BALANCING" and s["fault_names"] == []
    assert abs(s["phi_deg"]) < 3 and s["wheel_rpm"] > 4500
    line = ok(g, "status", "--once")
    assert line.startswith("BALANCING  phi") and "faults none" in line


def test_stream_log_plot(g, tmp_path):
    out = ok(g, "stream", "--count", "20", "--json")
    frames = [json.loads(x) for x in out.splitlines()]
    assert len(frames) == 20 and all(f["state"] == 3 for f in frames), frames[:2]
    # 20 Hz default, none lost: the frame counter counts every frame, sent or dropped.  Each
    # frame samples the tick at which the main loop sends it, a tick late when a request kept
    # the loop busy past its due tick (proto.c send_telemetry keeps the rate, not the
    # phase), so one interval may be 49 or 51 - the rate over the 20 frames stays 50.
    seqs = [f["seq"] for f in frames]
    assert all((b - a) & 0xFFFF == 1 for a, b in zip(seqs, seqs[1:])), seqs
    ticks = [f["tick"] for f in frames]
    assert all(abs(b - a - 50) <= 1 for a, b in zip(ticks, ticks[1:])), ticks
    assert abs(ticks[-1] - ticks[0] - 19 * 50) <= 1, ticks
    table = ok(g, "stream", "--count", "3")
    assert table.splitlines()[0].split()[:3] == ["tick", "phi", "alpha"]
    log = tmp_path / "run.csv"
    r = js(g, "log", log, "--duration", "1")
    # one second of the cart's time at 200 frames/s, whatever --speed the sim runs at
    assert 199 <= r["received"] <= 201 and r["lost"] == 0
    text = log.read_text()
    assert "# param k_alpha=-0.129150390625 duty/count" in text and text.rstrip().endswith("# end received=%d lost=0" % r["received"])
    png = tmp_path / "run.png"
    ok(g, "plot", log, "--png", png, "--channels", "phi,alpha,command")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10000


def test_step_against_the_model(g, tmp_path):
    png = tmp_path / "step.png"
    log = tmp_path / "step.csv"
    r = js(g, "step", "--m2", "100", "--pre", "0.5", "--duration", "4", "--cart", CART,
           "--png", png, "--log", log)
    assert js(g, "get", "m2") == {"m2": 0} and r["m2_restored"] == 0 and r["m2_step"] == 100
    assert r["lost"] == 0 and 895 <= r["samples"] <= 905            # 4.5 s of cart time at 200/s
    assert png.read_bytes()[:4] == b"\x89PNG" and "step_m2" in log.read_text()
    # Steady state of the step: alpha = M_2/K_alpha (-23.6 deg here), phi back to 0.
    # The simulated cart may stop anywhere within the band the gimbal's Coulomb
    # friction holds (N tau_c / |K_alpha|, ~4 deg; docs/model.md), which the
    # ideal-torque model lacks: agreement is asked to that band plus 15 % (with the
    # default dither the cart ends within 0.02 deg of the model).
    gm = load_cart(CART).gimbal_motor
    band = math.degrees(gm.N * gm.tau_c / abs(r["si_gains"]["K_alpha"]))
    model = r["model_alpha_final_deg"]
    assert -30 < model < -20, model
    assert abs(r["alpha_final_deg"] - model) < band + 0.15 * abs(model), (r, band)
    # the tilt's response (peak ~3.1 deg)
    assert 2.0 < r["model_phi_peak_deg"] < 4.0
    assert r["rms_diff_phi_deg"] < 0.6 * r["model_phi_peak_deg"], r
    assert js(g, "status", "--once")["state_name"] == "BALANCING"


def test_disarm_and_refusals(g):
    d = js(g, "disarm")
    assert (d["before"], d["state_name"]) == ("BALANCING", "READY")
    deadline = time.monotonic() + 20                    # braked, the cart falls over
    while abs(js(g, "status", "--once")["phi_deg"]) < 15:   # phi_limit 300 counts = 15 deg
        assert time.monotonic() < deadline, "the disarmed cart did not fall"
    # READY, fallen: ARM is refused, by name, and the still running flywheel is named
    status, _, err = g("arm")
    assert status == 16 and "TILT" in one_line(err) and "state READY" in err
    assert "flywheel is still turning" in err and "kept running in READY" in err
    # nothing to clear in READY: a no-op, like disarm in INIT
    status, out, err = g("clear-fault")
    assert status == 0 and out.strip() == "clear-fault: READY (unchanged: no fault latched)", err
    d = js(g, "disarm")
    assert (d["before"], d["state_name"]) == ("READY", "INIT")
    # INIT, fallen: refused before the flywheel spins up again
    status, _, err = g("arm", "--no-wait")
    assert status == 16 and "TILT" in one_line(err) and "state INIT" in err
    assert js(g, "status", "--once")["state_name"] == "INIT"
    ok(g, "defaults")
