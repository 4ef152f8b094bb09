"""Numbers given as options that no command can use - nan, inf, 1e400, 0, a
negative or an enormous time - are refused when the arguments are parsed, before
a port is opened or a file written: one line, exit status 2 (usage), never a
traceback and never a file left behind.  Against the stand-in device (the
firmware's dispatcher behind a pty, balancing for `step`), so a value that got
past the parser would reach the cart: `log x.csv --duration nan` once renamed an
empty log marked incomplete into place before its OverflowError."""

import os

import pytest

from gyrocart import cli, exits

GAINS = ["--K-alpha", "-0.1434", "--C-alpha", "0.0558", "--K-phi", "3.18"]
BAD = ["nan", "inf", "-inf", "1e400", "0", "-1", "1e7"]


def run(capsys, argv):
    capsys.readouterr()
    try:
        status = cli.main([str(a) for a in argv])
    except SystemExit as e:
        status = e.code
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    # argparse's usage lines (the first, and its indented continuation) precede its one line
    lines = [l for l in err.splitlines() if l.strip() and not l.startswith(("usage:", " "))]
    assert len(lines) == 1 and lines[0].startswith("gyrocart"), err
    return status, lines[0]


def device_commands(port, d):
    log, png = d / "x.csv", d / "x.png"
    return [
        (["--port", port, "status", "--duration"], []),
        (["--port", port, "stream", "--duration"], []),
        (["--port", port, "log", log, "--duration"], []),
        (["--port", port, "plot", "--png", png, "--duration"], []),
        (["--port", port, "plot", "--png", png, "--duration", "0.2", "--window"], []),
        (["--port", port, "step", "--m2", "20", "--no-plot", "--log", log, "--duration"], []),
        (["--port", port, "step", "--m2", "20", "--no-plot", "--log", log, "--pre"], []),
        (["--port", port, "arm", "--wait"], []),
        (["--port", port, "--timeout"], ["info"]),
        (["--port", port, "info", "--timeout"], []),
    ]


@pytest.mark.parametrize("value", BAD)
def test_time_options_of_the_device_commands(capsys, device, tmp_path, value, monkeypatch):
    monkeypatch.chdir(tmp_path)
    d = device("--state", "3")
    for before, after in device_commands(d.port, tmp_path):
        status, line = run(capsys, before + [value] + after)
        assert status == exits.USAGE, (before, line)
        assert "argument --" in line, line
        assert os.listdir(tmp_path) == [], (before, os.listdir(tmp_path))
    assert d.stop() == []          # nothing reached the cart: no ARM, no stream


def test_baud_rates_no_port_has(capsys, device, monkeypatch):
    d = device()
    for value in ("0", "-5", "99999999999999999999", "1e30"):
        status, line = run(capsys, ["--port", d.port, "--baud", value, "info"])
        assert status == exits.USAGE and "--baud" in line, line
    monkeypatch.setenv("GYROCART_BAUD", "99999999999999999999")
    status, line = run(capsys, ["--port", d.port, "info"])
    assert status == exits.USAGE and "GYROCART_BAUD" in line, line
    assert d.stop() == []


@pytest.mark.parametrize("argv, says", [
    (["model", "simulate"] + GAINS + ["--duration", "1e6", "--dt", "1e-6"], "samples"),
    (["model", "simulate"] + GAINS + ["--duration", "nan"], "--duration"),
    (["model", "simulate"] + GAINS + ["--dt", "inf"], "--dt"),
    (["model", "schedule", "--step-rpm", "1e-6"], "--step-rpm"),
])
def test_model_options_that_would_not_end_or_not_fit(capsys, tmp_path, monkeypatch, argv, says):
    monkeypatch.chdir(tmp_path)
    status, line = run(capsys, argv + ["--out" if argv[1] == "simulate" else "--png",
                                       tmp_path / ("x.csv" if argv[1] == "simulate" else "x.png")])
    assert status == exits.USAGE and says in line, line
    assert os.listdir(tmp_path) == []
