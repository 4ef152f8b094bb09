"""The command line as a whole: a missing command, global options on either side
of the command, option values that begin with a minus sign."""

import json

import pytest

from gyrocart import cli


def run(capsys, *argv):
    capsys.readouterr()
    try:
        status = cli.main([str(a) for a in argv])
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return status, out, err


def test_no_command_is_an_error_line(capsys, monkeypatch):
    monkeypatch.delenv("GYROCART_PORT", raising=False)
    status, out, err = run(capsys, "--port", "/dev/ttyNOPE")
    assert status == 2
    assert "gyrocart: error: no command given" in err


def test_model_without_subcommand_is_an_error_line(capsys):
    status, out, err = run(capsys, "model")
    assert status == 2 and "error: no subcommand given" in err


@pytest.mark.parametrize("argv", [
    ("--timeout", "0.5", "--retries", "1", "info"),
    ("info", "--timeout", "0.5", "--retries", "1"),
])
def test_connection_options_before_or_after_the_command(capsys, monkeypatch, argv):
    monkeypatch.delenv("GYROCART_PORT", raising=False)
    status, out, err = run(capsys, *argv)
    # parsed: the command gets as far as wanting a port
    assert status == 2 and "no port" in err and "invalid choice" not in err


@pytest.mark.parametrize("where", ["before", "after"])
def test_json_before_or_after_a_model_command(capsys, where):
    cmd = ["model", "analyze", "--K-alpha", "-0.1", "--C-alpha", "0.05", "--K-phi", "3"]
    argv = ["--json"] + cmd if where == "before" else cmd + ["--json"]
    status, out, err = run(capsys, *argv)
    assert status == 0
    assert "stable" in json.loads(out)


@pytest.mark.parametrize("form", [["--poles", "-60,-8,-6+3j,-6-3j"], ["--poles=-60,-8,-6+3j,-6-3j"]])
def test_poles_as_the_help_shows_them(capsys, form):
    status, out, err = run(capsys, "model", "design", "--method", "place", *form, "--json")
    assert status == 0, err
    assert json.loads(out)["method"].startswith("place")


def test_negative_number_in_exponent_form(capsys):
    status, out, err = run(capsys, "model", "analyze", "--K-alpha", "-0.1", "--C-alpha", "0.05",
                           "--K-phi", "3", "--psidot", "-1e-3", "--json")
    assert status == 0, err
    assert json.loads(out)["psidot"] == -1e-3


def test_bringup_refuses_json(capsys, tmp_path):
    status, out, err = run(capsys, "--port", tmp_path / "ttyNOPE", "bringup", "--json")
    assert status == 2 and "no --json" in err


def test_the_tool_design_help_example_parses():
    from gyrocart.tool.design import parse_poles
    assert cli.attach_negative_values(["design", "--poles", "-20+25j,-20-25j,-15,-1"]) == [
        "design", "--poles=-20+25j,-20-25j,-15,-1"]
    assert len(parse_poles("-20+25j,-20-25j,-15,-1")) == 4
