"""The command line run in-process, for tests of a user's mistakes: one line on
standard error, starting with "gyrocart: ", and the exit status."""

from gyrocart import cli


def run(capsys, *argv):
    """(status, stdout, the one error line) of `gyrocart ARGV`."""
    capsys.readouterr()
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1 and lines[0].startswith("gyrocart: "), err
    return status, out, lines[0]
