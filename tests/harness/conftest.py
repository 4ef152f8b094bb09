"""Fixtures for the HIL driver tests: the harness binary, the firmware's symbols."""

import os

import pytest

import hilclient


@pytest.fixture(scope="session")
def hil_bin():
    if not os.path.exists(hilclient.HIL_BIN):
        pytest.fail("%s is missing: run the tests through `make test`" % hilclient.HIL_BIN)
    return hilclient.HIL_BIN


@pytest.fixture(scope="session")
def syms(fw_elf):
    return hilclient.symbols(fw_elf)
