"""Bad input to the host tool (reliability/toolinput.py): every case gives its
documented non-zero exit status and one `gyrocart: ...` line, and the device cases
(real firmware on the simulated cart, over a pty) change no parameter."""

import pytest

from reliability import toolinput


@pytest.fixture(scope="module")
def result(hil_ready):
    return toolinput.run()


def test_bad_input_gives_clear_errors_and_nonzero_exits(result):
    bad = [(c.what, c.status_got, c.why, c.stderr[-200:]) for c in result.cases
           if not c.ok and c.what != toolinput.INCONSISTENT]
    assert not bad, bad
    assert len(result.cases) >= 25
    assert all(c.status_got != 0 for c in result.cases if c.what != toolinput.INCONSISTENT)


def test_device_parameters_unchanged_by_the_bad_commands(result):
    assert result.params_unchanged, result.params_detail


def test_impossible_inertias_are_refused(result):
    c = next(c for c in result.cases if c.what == toolinput.INCONSISTENT)
    assert c.ok, (c.status_got, c.stderr)
