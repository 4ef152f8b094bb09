"""Fixtures of the HIL tests (imported by each test module: a conftest.py here would clash
with the other test directories' `from conftest import ...`): the harness binary, the
firmware ELF, what the ELF can do.

A test that needs something this checkout does not have is skipped with the reason
(for example the harness before hil/ is built, or scenario criteria on a firmware
that does not speak the protocol yet); `make test` builds both before running.
GYROCART_HIL and GYROCART_ELF override the paths (to try another build).
"""

import os
import pytest

from repo_paths import ROOT


def _model_available():
    try:
        import gyrocart.model.plant  # noqa: F401
        return True
    except ImportError:
        return False


@pytest.fixture(scope="session")
def plant_model():
    if not _model_available():
        pytest.skip("gyrocart.model (the plant) is not in this checkout")


@pytest.fixture(scope="session")
def hil_binary(plant_model):
    from gyrocart.hil.harness import default_harness_path
    path = default_harness_path(str(ROOT))
    if not os.path.isfile(path):
        pytest.skip("%s not built (hil/hil.mk: make hil)" % path)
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
        pytest.skip("%s lacks the drivers' variables %s (tick phase, encoder counts)" % (elf, ", ".join(missing)))
    return elf


@pytest.fixture(scope="session")
def protocol_elf(hil_elf, hil_binary):
    from gyrocart.hil.probe import speaks_protocol
    if not speaks_protocol(hil_elf, hil_binary):
        pytest.skip("%s does not answer HELLO: the control and protocol glue has not landed" % hil_elf)
    return hil_elf


@pytest.fixture(scope="session")
def root():
    return ROOT
