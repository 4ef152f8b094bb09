"""Fixtures for the reliability checks: the harness binary present.  (This directory is
the package `reliability`, the checks themselves; pytest imports it from tests/system.)"""

import os

import pytest

from reliability import paths  # noqa: F401  (hil/ and tests/harness on sys.path)
import hilclient  # noqa: E402


@pytest.fixture(scope="session")
def hil_ready(fw_elf):
    if not os.path.exists(hilclient.HIL_BIN):
        pytest.fail("%s is missing: run the tests through `make test`" % hilclient.HIL_BIN)
    return fw_elf
