"""Fixtures of the tests that run gyrocart.hil (imported by each test module, `from
hilsim_fixtures import *`): the harness binary, the firmware ELF, what the ELF can do.

`make test` builds the harness and the firmware before it runs the suite, so a part that
is missing or a firmware without the drivers' variables or the protocol fails the test
that needs it, with the reason - it is never skipped.  GYROCART_HIL and GYROCART_ELF
override the paths (to try another build).
"""

import os

import pytest

from repo_paths import ROOT


@pytest.fixture(scope="session")
def hil_binary():
    from gyrocart.hil.harness import default_harness_path
    path = default_harness_path(str(ROOT))
    if not os.path.isfile(path):
        pytest.fail("%s is missing: run the tests through `make test` (hil/hil.mk builds it)" % path)
    return path


@pytest.fixture(scope="session")
def hil_elf(hil_binary):
    elf = os.environ.get("GYROCART_ELF") or str(ROOT / "firmware" / "build" / "gyrocart.elf")
    if not os.path.isfile(elf):
        pytest.fail("%s is missing: run the tests through `make test`" % elf)
    from gyrocart.hil.symbols import data_symbols
    syms = data_symbols(elf)
    missing = [s for s in ("ticks", "timing", "enc_tilt", "enc_gimbal") if s not in syms]
    if missing:
        pytest.fail("%s lacks the drivers' variables %s (tick phase, encoder counts)" % (elf, ", ".join(missing)))
    return elf


@pytest.fixture(scope="session")
def protocol_elf(hil_elf, hil_binary):
    from gyrocart.hil.probe import speaks_protocol
    if not speaks_protocol(hil_elf, hil_binary):
        pytest.fail("%s does not answer HELLO over the simulated serial line" % hil_elf)
    return hil_elf


@pytest.fixture(scope="session")
def root():
    return ROOT
