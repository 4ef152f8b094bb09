"""Shared pytest fixtures: paths of the repository and its build outputs."""

import pytest

from repo_paths import FW_ELF, ROOT


@pytest.fixture(scope="session")
def root():
    return ROOT


@pytest.fixture(scope="session")
def fw_elf():
    if not FW_ELF.exists():
        pytest.fail("%s is missing: run the tests through `make test`" % FW_ELF)
    return FW_ELF
