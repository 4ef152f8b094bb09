"""Fixtures for the reliability checks: the repository on sys.path (the `reliability`
package), the harness binary present."""

import os
import sys

import pytest

from repo_paths import ROOT

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from reliability import paths  # noqa: E402,F401  (hil/ and tests/harness on sys.path)
import hilclient  # noqa: E402


@pytest.fixture(scope="session")
def hil_ready(fw_elf):
    if not os.path.exists(hilclient.HIL_BIN):
        pytest.fail("%s is missing: run the tests through `make test`" % hilclient.HIL_BIN)
    return fw_elf
