"""Shared pytest fixtures: paths of the repository and its build outputs."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
FW_ELF = ROOT / "firmware" / "build" / "gyrocart.elf"
HOST_BUILD = ROOT / "build" / "host"


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def fw_elf():
    if not FW_ELF.exists():
        pytest.fail("%s is missing: run the tests through `make test`" % FW_ELF)
    return FW_ELF
