"""One table of exit statuses for the whole command (gyrocart.exits), the one
docs/usage.md shows, and every error class and command result taken from it."""

import importlib
import inspect
import pkgutil
import re

import gyrocart
from gyrocart import exits
from gyrocart.errors import GyrocartError

from repo_paths import ROOT


def error_classes():
    """Every GyrocartError subclass defined anywhere in the package."""
    for info in pkgutil.walk_packages(gyrocart.__path__, "gyrocart."):
        if not info.name.endswith("__main__"):      # that one runs the command
            importlib.import_module(info.name)
    seen, todo = set(), [GyrocartError]
    while todo:
        c = todo.pop()
        if c not in seen:
            seen.add(c)
            todo.extend(c.__subclasses__())
    return seen


def test_numbers_are_distinct():
    numbers = [n for n, _ in exits.TABLE]
    assert len(numbers) == len(set(numbers))


def test_every_error_class_has_a_status_of_the_table():
    table = dict(exits.TABLE)
    for c in error_classes():
        assert c.exit_status in table, "%s: exit status %r is not in gyrocart.exits" % (
            c.__qualname__, c.exit_status)


def test_a_failed_sim_criterion_is_not_a_protocol_error():
    from gyrocart.protocol.messages import ProtocolError
    assert exits.CHECK_FAILED != ProtocolError.exit_status
    src = inspect.getsource(importlib.import_module("gyrocart.hil.cli"))
    assert "exits.CHECK_FAILED" in src and not re.search(r"return\s+[1-9]", src)


def test_usage_md_shows_the_table():
    text = (ROOT / "docs" / "usage.md").read_text()
    assert exits.markdown_table() in text
    rows = re.findall(r"^\| (\d+) \| ", text, re.M)
    assert [int(r) for r in rows] == [n for n, _ in exits.TABLE]
