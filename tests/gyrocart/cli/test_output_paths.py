"""Outputs that cannot be written are one line with exits.OUTPUT_FILE, found
before the work starts: no simulation is run, no figure computed, no cart asked."""

import pytest

from gyrocart import exits

from one_line import run
from repo_paths import FW_ELF

GAINS = ["--K-alpha", "-0.1", "--C-alpha", "0.05", "--K-phi", "3"]


@pytest.fixture
def no_work(monkeypatch):
    """Any simulation, figure or schedule design started fails the test."""
    def forbidden(*a, **k):
        raise AssertionError("the work started before the outputs were checked")
    from gyrocart.hil import runner
    from gyrocart.model import dynamics, figures, schedule
    monkeypatch.setattr(runner.Runner, "run", forbidden)
    monkeypatch.setattr(figures, "make_figures", forbidden)
    monkeypatch.setattr(dynamics, "simulate", forbidden)
    monkeypatch.setattr(schedule, "design_schedule", forbidden)


@pytest.fixture
def a_file(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    return f


@pytest.mark.parametrize("argv, flag", [
    (["model", "figures", "--out", "/dev/null/x"], "--out"),
    (["model", "simulate", "--png", "/nonexist/x.png"] + GAINS, "--png"),
    (["model", "simulate", "--out", "/nonexist/x.csv"] + GAINS, "--out"),
    (["model", "schedule", "--png", "/nonexist/x.png"], "--png"),
])
def test_model_outputs(capsys, no_work, argv, flag):
    status, out, err = run(capsys, *argv)
    assert status == exits.OUTPUT_FILE and flag in err and "cannot write" in err
    assert out == ""


def test_figures_out_naming_an_existing_file(capsys, no_work, a_file):
    status, _, err = run(capsys, "model", "figures", "--out", a_file)
    assert status == exits.OUTPUT_FILE and "not a directory" in err


@pytest.mark.parametrize("flag, path", [("--out", "/dev/null/x"), ("--csv", "/nonexist/x.csv"),
                                        ("--png", "/nonexist/x.png"), ("--plot", "/nonexist/x.png"),
                                        ("--vcd", "/nonexist/x.vcd")])
def test_sim_outputs_checked_before_the_run(capsys, no_work, flag, path):
    status, out, err = run(capsys, "sim", "balance", "--elf", FW_ELF, flag, path)
    assert status == exits.OUTPUT_FILE and path in err


@pytest.mark.parametrize("argv", [
    ["plot", "--png", "/nonexist/x.png", "--duration", "1"],
    ["step", "--m2", "10", "--png", "/nonexist/x.png"],
    ["step", "--m2", "10", "--no-plot", "--log", "/nonexist/x.csv"],
    ["log", "/nonexist/x.csv", "--duration", "1"],
    ["backup", "/nonexist/x.toml"],
])
def test_device_outputs_checked_before_the_port_is_opened(capsys, argv, tmp_path):
    # the port does not exist either: an output checked first gives OUTPUT_FILE, not NO_SUCH_PORT
    status, out, err = run(capsys, "--port", tmp_path / "ttyNOPE", *argv)
    assert status == exits.OUTPUT_FILE, err
