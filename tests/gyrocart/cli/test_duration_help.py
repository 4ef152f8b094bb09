"""Every --duration says the same thing in its --help: the shared text
(tool.common.DURATION_HELP), not a restatement of it with small changes."""

import pytest

from gyrocart import cli
from gyrocart.tool.common import DURATION_HELP


@pytest.mark.parametrize("command", [["status"], ["stream"], ["log"], ["plot"], ["step"]])
def test_duration_help_is_the_shared_text(capsys, command):
    with pytest.raises(SystemExit):
        cli.main(command + ["--help"])
    text = " ".join(capsys.readouterr().out.split())
    shared = " ".join(DURATION_HELP.split("stop after ", 1)[1].split())   # log: "record S ..."
    assert shared in text, text
