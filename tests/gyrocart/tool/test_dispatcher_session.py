"""Every device command against the firmware's OWN protocol code (frame.c,
proto.c, params.c, storage.c compiled for the host: tests/gyrocart/tool/pty_device.c)
behind a real pty, through pyserial.

This is not the simulated firmware: the control side there is a fake (two
states, synthetic telemetry), so these tests check the exchange - discovery,
units, atomic sets, storage, backups, telemetry accounting, retries and
restarts - not control behaviour.  The same flows against `gyrocart sim
--pty` are in test_sim_end_to_end.py.
"""

import csv
import json
import os
import re
import time

import pytest

from repo_paths import ROOT


def table_names():
    """Parameter names in id order, from the firmware's table itself."""
    with open(os.path.join(ROOT, "firmware", "logic", "param_table.h")) as f:
        return re.findall(r'X\(\s*\w+\s*,\s*"(\w+)"', f.read())


def one_line(err):
    lines = [l for l in err.splitlines() if l.strip() and "warning" not in l]
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    assert "Traceback" not in err
    return lines[0]


def get(gyrocart, port, *names):
    status, out, err = gyrocart("--port", port, "--json", "get", *names)
    assert status == 0, err
    return json.loads(out)


def test_info(gyrocart, device):
    d = device("--version", "hostdev-7")
    status, out, err = gyrocart("--port", d.port, "info")
    assert status == 0, err
    assert "hostdev-7" in out and "stack      1234 bytes" in out
    status, out, _ = gyrocart("--port", d.port, "info", "--json")
    info = json.loads(out)
    assert info["identity"]["fw_version"] == "hostdev-7"
    assert info["identity"]["param_count"] == len(table_names())
    assert info["status"]["uptime"] > 0
    assert info["status"]["boot_flag_names"] == ["defaults", "eeprom-blank"]


def test_params_table_from_the_firmware(gyrocart, device):
    d = device()
    status, out, err = gyrocart("--port", d.port, "params", "--json")
    assert status == 0, err
    rows = json.loads(out)
    assert [r["name"] for r in rows] == table_names()
    assert all(r["value"] == r["default"] and not r["changed"] for r in rows)
    status, out, _ = gyrocart("--port", d.port, "params")
    header = out.splitlines()[0].split()
    assert header == ["name", "value", "unit", "range", "default", "class", "changed"]


def test_set_is_atomic_and_checked(gyrocart, device):
    d = device()
    status, out, err = gyrocart("--port", d.port, "set", "k_alpha=-0.08", "m2=5")
    assert status == 0, err
    assert "rounded" in out                     # -0.08 is not a multiple of 2^-Q
    before = get(gyrocart, d.port, "k_alpha", "m2")
    assert before["m2"] == 5 and abs(before["k_alpha"] + 0.08) < 2 ** -8
    # one bad value: nothing is sent, nothing changes
    status, _, err = gyrocart("--port", d.port, "set", "k_alpha=-0.1", "m2=9999")
    assert status == 18 and "out of range" in one_line(err) and "nothing was sent" in err
    status, _, err = gyrocart("--port", d.port, "set", "k_alpha=-0.1", "no_such=1")
    assert status == 18 and "unknown parameter" in one_line(err)
    status, _, err = gyrocart("--port", d.port, "set", "k_alpha")
    assert status == 18
    assert get(gyrocart, d.port, "k_alpha", "m2") == before
    status, out, _ = gyrocart("--port", d.port, "params")
    changed = [l.split()[0] for l in out.splitlines()[2:] if l.rstrip().endswith("*")]
    assert changed == ["k_alpha", "m2"]


def test_save_load_defaults(gyrocart, device):
    d = device()
    assert gyrocart("--port", d.port, "set", "wheel_rpm=4500")[0] == 0
    status, out, err = gyrocart("--port", d.port, "save")
    assert status == 0 and "slot A, record 1" in out, err
    assert gyrocart("--port", d.port, "defaults")[0] == 0
    assert get(gyrocart, d.port, "wheel_rpm") == {"wheel_rpm": 5000}
    status, out, _ = gyrocart("--port", d.port, "--json", "load")
    assert status == 0 and json.loads(out)["slot"] == 0
    assert get(gyrocart, d.port, "wheel_rpm") == {"wheel_rpm": 4500}
    status, out, _ = gyrocart("--port", d.port, "info", "--json")
    assert json.loads(out)["status"]["ee_seq"] == 1


def test_load_and_defaults_refused_while_balancing(gyrocart, device):
    """LOAD and DEFAULTS apply a whole set: while BALANCING one that would change a
    parameter of class idle is refused whole, in one line saying why; one that
    leaves every idle parameter as it is passes."""
    d = device("--arm-state", "3")
    assert gyrocart("--port", d.port, "set", "wheel_rpm=4500")[0] == 0     # idle
    assert gyrocart("--port", d.port, "save")[0] == 0
    assert gyrocart("--port", d.port, "set", "wheel_rpm=5000", "k_phi=2")[0] == 0

    def refused(command):
        status, out, err = gyrocart("--port", d.port, command)
        line = one_line(err)
        assert status == 16 and "BALANCING" in line and "class idle" in line, err
        assert "disarm first" in line and "nothing was changed" in line, err

    status, out, _ = gyrocart("--port", d.port, "--json", "arm", "--no-wait")
    assert status == 0 and json.loads(out)["state_name"] == "BALANCING"
    refused("load")                                    # the record's wheel_rpm is 4500
    assert get(gyrocart, d.port, "wheel_rpm", "k_phi") == {"wheel_rpm": 5000, "k_phi": 2}
    assert gyrocart("--port", d.port, "defaults")[0] == 0      # wheel_rpm is its default
    assert get(gyrocart, d.port, "k_phi")["k_phi"] != 2

    assert gyrocart("--port", d.port, "disarm")[0] == 0
    assert gyrocart("--port", d.port, "set", "wheel_rpm=4500")[0] == 0
    assert gyrocart("--port", d.port, "arm", "--no-wait")[0] == 0
    refused("defaults")
    assert get(gyrocart, d.port, "wheel_rpm") == {"wheel_rpm": 4500}
    status, out, err = gyrocart("--port", d.port, "--json", "load")   # as in the record
    assert status == 0 and json.loads(out)["slot"] == 0, err


def test_backup_and_restore(gyrocart, device, tmp_path):
    d = device()
    f = tmp_path / "cart.toml"
    assert gyrocart("--port", d.port, "set", "k_phi=0.75", "tilt_trim=-12")[0] == 0
    status, out, err = gyrocart("--port", d.port, "backup", f)
    assert status == 0, err
    text = f.read_text()
    assert 'fw_version = "hostdev-1"' in text and "k_phi" in text
    assert gyrocart("--port", d.port, "backup", f)[0] == 6       # never overwritten silently
    assert gyrocart("--port", d.port, "defaults")[0] == 0
    status, out, err = gyrocart("--port", d.port, "restore", f)
    assert status == 0 and "warning" not in err, err
    assert get(gyrocart, d.port, "k_phi", "tilt_trim") == {"k_phi": 0.75, "tilt_trim": -12}

    # cut in half, still valid TOML: fewer parameters than the header's param_count
    lines = text.splitlines(True)
    first = next(i for i, x in enumerate(lines) if x.startswith("[params]"))
    half = tmp_path / "half.toml"
    half.write_text("".join(lines[:first + 1 + 10]))
    assert gyrocart("--port", d.port, "defaults")[0] == 0
    status, _, err = gyrocart("--port", d.port, "restore", half)
    line = one_line(err)
    assert status == 3 and "holds 10 of the" in line and "incomplete" in line and "--partial" in line
    assert get(gyrocart, d.port, "k_phi") != {"k_phi": 0.75}             # nothing restored
    status, out, err = gyrocart("--port", d.port, "restore", half, "--partial")
    assert status == 0 and "10 parameters restored" in out and "incomplete" in err, err
    nohead = tmp_path / "nohead.toml"
    nohead.write_text(re.sub(r"^param_count = .*$", "", text, flags=re.M))
    status, _, err = gyrocart("--port", d.port, "restore", nohead)
    assert status == 3 and "no param_count" in one_line(err)


def duty_max_line(backup):
    """The backup's duty_max line as written (its alignment follows the longest name)."""
    line = re.search(r"^duty_max\s*=\s*500\b.*$", backup.read_text(), re.M)
    assert line, "no duty_max = 500 line in the backup"
    return line.group(0)


def test_restore_onto_another_version(gyrocart, device, tmp_path):
    old = device("--version", "v1.0", "--build-id", "11111111")
    f = tmp_path / "old.toml"
    assert gyrocart("--port", old.port, "set", "duty_max=500")[0] == 0
    assert gyrocart("--port", old.port, "backup", f)[0] == 0
    new = device("--version", "v2.0", "--build-id", "22222222")
    status, _, err = gyrocart("--port", new.port, "restore", f)
    assert status == 0
    assert "backup is from firmware v1.0" in err and "mapping parameters by name" in err
    assert get(gyrocart, new.port, "duty_max") == {"duty_max": 500}

    # a parameter the new firmware no longer has: refused, nothing applied
    gone = tmp_path / "gone.toml"
    gone.write_text(f.read_text().replace("[params]\n", "[params]\nold_gain = 3\n")
                    .replace(duty_max_line(f), "duty_max = 400"))
    status, _, err = gyrocart("--port", new.port, "restore", gone)
    assert status == 19 and "old_gain" in one_line(err)
    assert get(gyrocart, new.port, "duty_max") == {"duty_max": 500}
    status, _, err = gyrocart("--port", new.port, "restore", gone, "--skip-missing")
    assert status == 0 and "not restored" in err and "old_gain" in err
    assert get(gyrocart, new.port, "duty_max") == {"duty_max": 400}

    # a value outside the new firmware's range: refused, nothing applied
    bad = tmp_path / "bad.toml"
    bad.write_text(f.read_text().replace(duty_max_line(f), "duty_max = 900"))
    status, _, err = gyrocart("--port", new.port, "restore", bad)
    assert status == 19 and "duty_max" in one_line(err)
    assert get(gyrocart, new.port, "duty_max") == {"duty_max": 400}

    junk = tmp_path / "junk.toml"
    junk.write_text("this is = not [a backup")
    assert gyrocart("--port", new.port, "restore", junk)[0] == 3


def test_arm_disarm_status(gyrocart, device):
    d = device()
    # the stand-in's fake control side goes to state 1 (SPINUP) and stays: one ARM
    status, out, _ = gyrocart("--port", d.port, "--json", "arm", "--no-wait")
    assert status == 0 and json.loads(out)["state"] == 1 and json.loads(out)["state_name"] == "SPINUP"
    status, out, _ = gyrocart("--port", d.port, "status", "--once", "--json")
    s = json.loads(out)
    assert s["state"] == 1 and s["wheel_rpm"] == 5000 and s["lost"] == 0
    status, out, _ = gyrocart("--port", d.port, "status", "--duration", "0.3")
    assert status == 0 and out.startswith("SPINUP     phi")
    assert gyrocart("--port", d.port, "disarm")[0] == 0
    assert d.stop().count("arm") == 1


def test_retry_resends_the_same_request(gyrocart, device):
    """Two ARM replies lost: the tool resends the same frame, and the firmware
    recognises the resends - the cart is armed exactly once."""
    d = device("--drop-type", "20", "--drop-replies", "2")
    status, out, err = gyrocart("--port", d.port, "arm", "--no-wait")
    assert status == 0, err
    events = d.stop()
    assert events.count("arm") == 1 and events.count("dropped a0") == 2


def test_timeout_is_bounded(gyrocart, device):
    d = device("--drop-type", "20", "--drop-replies", "100")
    t0 = time.monotonic()
    status, _, err = gyrocart("--port", d.port, "arm", "--no-wait", "--retries", "2", "--timeout", "0.05")
    assert time.monotonic() - t0 < 3
    assert status == 14
    assert "no reply to ARM after 3 attempts" in one_line(err)
    assert d.stop().count("arm") == 1


def test_device_dies_during_set(gyrocart, device):
    d = device("--die-on", "12")
    status, _, err = gyrocart("--port", d.port, "set", "m2=3", "--retries", "1")
    assert status == 14
    assert "may or may not have applied it" in one_line(err)


def test_device_restarts_during_set(gyrocart, device):
    """The cart restarts on receiving the set and comes back 150 ms later; its
    BOOT frame (sent by the firmware's dispatcher) reports the restart."""
    d = device("--reset-on", "12")
    status, _, err = gyrocart("--port", d.port, "set", "m2=3")
    assert status == 15
    assert "restarted during PARAM_SET (boot frame" in one_line(err)


def test_restart_seen_in_uptime_when_boot_frame_lost(gyrocart, device):
    d = device("--reset-on", "12", "--drop-boot")
    time.sleep(0.6)                      # uptime before > uptime after the restart
    status, _, err = gyrocart("--port", d.port, "set", "m2=3")
    assert status == 15
    assert "restarted during set (uptime now" in one_line(err)
    assert "dropped c1" in d.stop()


def test_restart_seen_in_reset_counters(gyrocart, device):
    """Right after start-up the uptime alone cannot tell; a reset counter can."""
    d = device("--reset-on", "12", "--drop-boot", "--count-resets", "--silent-ms", "20")
    status, _, err = gyrocart("--port", d.port, "set", "m2=3")
    assert status == 15 and "restarted during set (uptime now" in one_line(err)


def test_boot_frame_before_the_handshake_is_not_an_error(gyrocart, device):
    """A cart that has just started sends BOOT before the tool is connected."""
    d = device()
    status, out, err = gyrocart("--port", d.port, "get", "m2")
    assert status == 0, err


def test_stream_counts_lost_frames(gyrocart, device, tmp_path):
    d = device("--drop-telem", "5")
    status, out, err = gyrocart("--port", d.port, "stream", "--count", "30", "--rate", "100",
                                "--json")
    assert status == 0, err
    rows = [json.loads(l) for l in out.splitlines()]
    assert len(rows) == 30
    gaps = sum((b["seq"] - a["seq"]) - 1 for a, b in zip(rows, rows[1:]))
    assert gaps > 0 and "%d lost" % gaps in err
    d.stop()
    # a log on a fresh device, so that every drop it reports belongs to the log
    d = device("--drop-telem", "5")
    log = tmp_path / "run.csv"
    status, out, err = gyrocart("--port", d.port, "log", log, "--duration", "1", "--rate", "100")
    assert status == 0, err
    dropped = [int(e.split()[-1]) for e in d.stop() if e.startswith("dropped c0 seq ")]
    lines = log.read_text().splitlines()
    received, lost = map(int, re.match(r"# end received=(\d+) lost=(\d+)", lines[-1]).groups())
    seqs = [int(row[1]) for row in csv.reader(l for l in lines if l[:1].isdigit())]
    assert len(seqs) == received and seqs == sorted(seqs)
    total = received + lost                     # frames the firmware numbered meanwhile
    assert total >= 50 and total == seqs[-1] - seqs[0] + 1
    # every 5th frame is swallowed on the wire: each one between the first and the last
    # frame received is counted, and nothing else (a drop before the first or after the
    # last cannot be seen; how many frames go by until the stop depends on the load)
    assert abs(lost - total / 5) <= 1
    assert lost == len([q for q in dropped if seqs[0] < q < seqs[-1]])


def test_log_header_records_firmware_and_parameters(gyrocart, device, tmp_path, monkeypatch):
    d = device("--version", "hostdev-log")
    assert gyrocart("--port", d.port, "set", "k_phidot=0.5")[0] == 0
    log = tmp_path / "run.csv"
    status, out, err = gyrocart("--port", d.port, "--json", "log", log, "--duration", "0.5")
    assert status == 0, err
    assert json.loads(out)["lost"] == 0
    from gyrocart.device.logfile import read_log
    meta, params, data = read_log(log)
    assert meta["fw_version"] == "hostdev-log"
    assert list(params) == table_names() and params["k_phidot"] == 0.5
    assert len(data["tick"]) >= 80 and (data["tick"][1:] > data["tick"][:-1]).all()
    assert gyrocart("--port", d.port, "log", log, "--duration", "0.5")[0] == 6   # exists: kept (an output error)
    png = tmp_path / "run.png"
    status, out, err = gyrocart("plot", log, "--png", png, "--channels", "phi,alpha")
    assert status == 0, err
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    status, out, err = gyrocart("--json", "plot", log, "--png", png, "--channels", "phi")
    assert status == 0, err
    assert json.loads(out) == {"file": str(log), "channels": ["phi"],
                               "samples": len(data["tick"]), "png": str(png)}
    assert gyrocart("plot", log, "--json")[0] == 2        # a window: no JSON to print
    assert gyrocart("plot", log, "--png", png, "--channels", "nope")[0] == 2
    assert gyrocart("plot", tmp_path / "missing.csv", "--png", png)[0] == 3
    for var in ("DISPLAY", "WAYLAND_DISPLAY"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    status, _, err = gyrocart("plot", log)          # a window, but no display
    assert status == 2 and "use --png" in one_line(err)


def test_restart_during_log_seen_when_boot_frame_lost(gyrocart, device, tmp_path):
    """Without the BOOT frame the stream falls silent; STATUS tells why."""
    d = device("--reset-after-ms", "1500", "--drop-boot")
    status, _, err = gyrocart("--port", d.port, "log", tmp_path / "cut.csv", "--duration", "5",
                              "--rate", "50")
    assert status == 15 and "restarted during the stream (uptime now" in one_line(err)


def test_restart_during_log_keeps_what_was_recorded(gyrocart, device, tmp_path):
    d = device("--reset-after-ms", "2000")
    log = tmp_path / "cut.csv"
    status, _, err = gyrocart("--port", d.port, "log", log, "--duration", "5", "--rate", "50")
    assert status == 15 and "restarted during the stream (boot frame" in one_line(err)
    text = log.read_text()
    assert text.splitlines()[-1].endswith("incomplete")
    assert len([l for l in text.splitlines() if l and l[0].isdigit()]) > 20


def test_live_plot_to_file(gyrocart, device, tmp_path):
    d = device()
    png = tmp_path / "live.png"
    status, out, err = gyrocart("--port", d.port, "plot", "--duration", "0.4", "--png", png)
    assert status == 0, err
    assert png.read_bytes()[:4] == b"\x89PNG"


def test_step_device_side(gyrocart, device, tmp_path):
    """The device half of `step`: m2 stepped during the recording and put back; refused
    unless the cart is balancing."""
    status, _, err = gyrocart("--port", device().port, "step", "--m2", "20", "--no-plot")
    assert status == 16 and "needs a balancing cart, this one is INIT" in one_line(err)
    d = device("--state", "3")
    log = tmp_path / "step.csv"
    status, out, err = gyrocart("--port", d.port, "--json", "step", "--m2", "20", "--pre", "0.2",
                                "--duration", "0.4", "--no-plot", "--log", log)
    assert status == 0, err
    r = json.loads(out)
    assert r["m2_step"] == 20 and r["m2_restored"] == 0 and r["samples"] > 80
    assert get(gyrocart, d.port, "m2") == {"m2": 0}
    assert "# step_m2=20" in log.read_text()
    status, _, err = gyrocart("--port", d.port, "step", "--m2", "5000", "--no-plot")
    assert status == 18 and "out of range" in one_line(err)


def test_design_reports_missing_model(gyrocart, device, monkeypatch):
    """An installation whose gyrocart.model lacks what the tuner needs: design
    says so with status 20 (a None in sys.modules fails the import as if absent)."""
    import importlib
    import sys
    importlib.import_module("gyrocart.model.design")
    monkeypatch.delattr(sys.modules["gyrocart.model"], "design")
    monkeypatch.setitem(sys.modules, "gyrocart.model.design", None)
    d = device()
    status, _, err = gyrocart("--port", d.port, "design", "--cart", "x.toml",
                              "--gains", "K_alpha=-0.3,C_alpha=0.05,K_phi=1.2")
    assert status == 20 and "plant model" in one_line(err)


def test_port_lost_mid_command(device, tmp_path):
    """The cart's end disappears during a log (a USB adapter pulled): a real
    `gyrocart` process ends with one line and its own status."""
    import os
    import subprocess
    import sys
    d = device()
    env = dict(os.environ, GYROCART_PORT=d.port)
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "log", str(tmp_path / "x.csv"),
                             "--duration", "5"], stderr=subprocess.PIPE, text=True, env=env)
    part = tmp_path / "x.csv.part"
    deadline = time.monotonic() + 20
    while not part.exists() and time.monotonic() < deadline:   # the log is running
        time.sleep(0.05)
    time.sleep(0.3)
    d.proc.kill()                      # the pty's other end closes
    d.proc.wait()
    d.events = []
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 22, err
    assert "while reading" in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def start_cli(port, *argv):
    """A real `gyrocart` process (for signals); stderr piped.  SIGINT as at a terminal:
    a test suite run in the background (`make test &`, nohup) ignores SIGINT, which its
    children would inherit, and Python then does not turn Ctrl-C into KeyboardInterrupt."""
    import os
    import signal
    import subprocess
    import sys
    env = dict(os.environ, GYROCART_PORT=port, GYROCART_PROGRESS="1")
    return subprocess.Popen([sys.executable, "-m", "gyrocart"] + [str(a) for a in argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def wait_for(proc, text, timeout=20):
    """Read the process's stderr until a line contains `text`."""
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        seen.append(line)
        if text in line:
            return
    raise AssertionError("never saw %r in %r" % (text, seen))


def test_ctrl_c_during_step_puts_m2_back(gyrocart, device):
    import signal
    d = device("--state", "3")
    proc = start_cli(d.port, "step", "--m2", "25", "--pre", "0.2", "--duration", "10",
                     "--no-plot")
    wait_for(proc, "m2 = 25 applied")                     # the step is on ...
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=10)
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert get(gyrocart, d.port, "m2") == {"m2": 0}       # ... and off again
    assert [e for e in d.stop() if e.startswith("telem_period")][-1] == "telem_period 0"


def test_ctrl_c_during_stream_stops_the_stream(device):
    import signal
    d = device()
    proc = start_cli(d.port, "stream", "--rate", "50")
    assert proc.stdout.readline().split()[0] == "tick"     # header, then rows
    proc.stdout.readline()
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=10)
    assert proc.returncode == 130
    periods = [e for e in d.stop() if e.startswith("telem_period")]
    assert periods == ["telem_period 20", "telem_period 0"]   # started at 50 Hz, stopped
