"""Shared pytest fixtures: paths of the repository and its build outputs, the command
line run in-process."""

import signal

import pytest

from repo_paths import FW_ELF, ROOT

# Ctrl-C as at a terminal, however the suite was started: a job started in the background
# by a non-interactive shell (a CI runner, `make test &`) inherits SIGINT ignored, and so
# would every tool the tests start - the tests that press Ctrl-C need it to arrive.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def fw_elf():
    if not FW_ELF.exists():
        pytest.fail("%s is missing: run the tests through `make test`" % FW_ELF)
    return FW_ELF


@pytest.fixture
def gyrocart(capsys, monkeypatch):
    """gyrocart(*argv) -> (exit status, stdout, stderr) of the real command line,
    run in this process (faster than a new interpreter each time)."""
    from gyrocart import cli
    monkeypatch.delenv("GYROCART_PORT", raising=False)
    monkeypatch.delenv("GYROCART_BAUD", raising=False)

    def run(*argv):
        capsys.readouterr()
        status = cli.main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return status, out, err
    return run
