"""Every command's --help: a description, an example to copy, and one meaning of
--duration (the cart's own time) wherever there is one."""

import argparse

import pytest

from gyrocart import cli


def commands(parser=None, path=()):
    """(path, parser) of every command and subcommand."""
    parser = parser or cli.build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield path + (name,), sub
                yield from commands(sub, path + (name,))


ALL = sorted(commands(), key=lambda c: c[0])


def test_every_command_is_found():
    names = {" ".join(p) for p, _ in ALL}
    assert {"info", "set", "sim", "model", "model analyze", "model schedule", "bringup"} <= names
    assert len(names) >= 27


@pytest.mark.parametrize("path", [p for p, _ in ALL], ids=lambda p: " ".join(p))
def test_help_has_a_description_and_an_example(capsys, path):
    with pytest.raises(SystemExit) as e:
        cli.main(list(path) + ["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    parser = dict(ALL)[path]
    assert parser.description and len(parser.description.split()) >= 5, out
    head, sep, examples = out.partition("\nexample")
    assert sep, "no example in `gyrocart %s --help`" % " ".join(path)
    lines = [l.strip() for l in examples.splitlines()[1:] if l.strip()]
    assert lines and all(l.startswith("gyrocart ") for l in lines), examples
    # the example names this command
    assert any(" ".join(path) in l for l in lines), lines


@pytest.mark.parametrize("path", [p for p, s in ALL if any(
    "--duration" in a.option_strings for a in s._actions)], ids=lambda p: " ".join(p))
def test_duration_is_the_carts_time_in_every_help(path):
    parser = dict(ALL)[path]
    (a,) = [a for a in parser._actions if "--duration" in a.option_strings]
    assert "cart's" in a.help and "time" in a.help, (path, a.help)
