"""`gyrocart bringup`'s session handling against the stand-in device (pty_device:
the firmware's protocol code behind a real pty, with a fake control side): answers
from a file or stdin, skipping, quitting, running out of answers, the log, and bad
options.  Nothing here drives a motor; what the steps find is tested on the
simulated cart (test_bringup_sim.py) and in test_bringup_logic.py."""

import io
import sys


def answers(tmp_path, *lines):
    p = tmp_path / "answers.txt"
    p.write_text("".join(line + "\n" for line in lines))
    return str(p)


def test_every_step_skipped_changes_nothing(gyrocart, device, tmp_path):
    d = device()
    log = tmp_path / "s.log"
    status, out, err = gyrocart("--port", d.port, "bringup", "--log", log,
                                "--answers", answers(tmp_path, "s", "s", "s", "s"))
    assert status == 0, err
    for tag in ("[tilt.index]", "[gimbal.rest]", "[motor.pulse]", "[flywheel.start]"):
        assert tag in out
    assert "nothing to change" in out and "bring-up done, nothing changed" in out
    text = log.read_text()
    assert text.count(" skip ") == 4 and "PARAM_SET" not in text and "MOTOR_TEST" not in text
    assert "tilt_sign=1" in text                  # the parameters in force, logged at the start
    events = d.stop()
    assert not [e for e in events if e.startswith(("motor_test", "arm"))], events


def test_answers_from_stdin(gyrocart, device, tmp_path, monkeypatch):
    d = device()
    monkeypatch.setattr(sys, "stdin", io.StringIO("s\ns\ns\ns\n"))
    status, out, err = gyrocart("--port", d.port, "bringup", "--log", tmp_path / "i.log")
    assert status == 0, err
    assert "nothing to change" in out


def test_quit_and_running_out_of_answers_write_nothing(gyrocart, device, tmp_path):
    d = device()
    status, out, err = gyrocart("--port", d.port, "bringup", "--log", tmp_path / "q.log",
                                "--answers", answers(tmp_path, "s", "q"))
    assert status == 24, err
    assert "before anything was written" in err and "(quit)" in err
    status, out, err = gyrocart("--port", d.port, "bringup", "--log", tmp_path / "e.log",
                                "--answers", answers(tmp_path, "s"))
    assert status == 24 and "no more answers" in err
    assert "PARAM_SET" not in (tmp_path / "e.log").read_text()
    assert not [e for e in d.stop() if e.startswith(("motor_test", "arm"))]


def test_steps_option_runs_only_those(gyrocart, device, tmp_path):
    d = device()
    status, out, err = gyrocart("--port", d.port, "bringup", "--log", tmp_path / "m.log",
                                "--steps", "motor", "--answers", answers(tmp_path, "s"))
    assert status == 0, err
    assert "[motor.pulse]" in out and "[tilt." not in out and "[flywheel." not in out


def test_log_is_never_overwritten(gyrocart, device, tmp_path):
    d = device()
    log = tmp_path / "old.log"
    log.write_text("keep me\n")
    status, _, err = gyrocart("--port", d.port, "bringup", "--log", log,
                              "--answers", answers(tmp_path, "s", "s", "s", "s"))
    assert status == 6 and "never overwritten" in err
    assert log.read_text() == "keep me\n"


def test_bad_options(gyrocart, tmp_path):
    for argv, what in ((["--steps", "tilt,spin"], "unknown step"),
                       (["--pulse-duty", "300"], "--pulse-duty"),
                       (["--pulse-ms", "0"], "--pulse-ms")):
        status, _, err = gyrocart("--port", "/dev/null", "bringup", "--log", tmp_path / "x.log", *argv)
        assert status == 2 and what in err, (argv, err)
    assert not (tmp_path / "x.log").exists()


def test_no_cart_no_log_left_behind(gyrocart, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, _, err = gyrocart("--port", tmp_path / "ttyNOPE", "bringup", "--answers", answers(tmp_path))
    assert status == 10 and "no such port" in err, err
    assert not list(tmp_path.glob("bringup-*.log"))


def test_sim_hand_needs_pty(gyrocart):
    status, _, err = gyrocart("sim", "bringup", "--hand")
    assert status == 2 and "--hand needs --pty" in err


def test_wiring_section_is_checked(tmp_path):
    import pytest
    from gyrocart.errors import InputFileError
    from gyrocart.hil.harness import repo_root
    from gyrocart.hil.scenario import load_scenario
    base = open("%s/hil/scenarios/bringup.toml" % repo_root()).read()
    good = tmp_path / "good.toml"
    good.write_text(base + "\n[wiring]\nreverse_gimbal_motor = true\n")
    assert load_scenario(str(good), repo_root()).wiring["reverse_gimbal_motor"] is True
    for extra, what in (("reverse_tach = true", "unknown key"),
                        ("reverse_tilt_encoder = 1", "true or false")):
        bad = tmp_path / "bad.toml"
        bad.write_text(base + "\n[wiring]\n" + extra + "\n")
        with pytest.raises(InputFileError, match=what):
            load_scenario(str(bad), repo_root())
