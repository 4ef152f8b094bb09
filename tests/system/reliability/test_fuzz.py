"""Protocol fuzzing, the CI pass: both protocol fuzz targets (raw bytes into the deframer; valid
frames around fuzzed payloads into the dispatcher) under ASan and UBSan for a bounded
time, from the kept corpus.  Any crash, hang (> 10 s for one input), sanitizer report
or oracle failure (tests/firmware/fuzz/*.c) fails the test; `make reliability` runs 10^6 inputs."""

import sys
import threading

import pytest

from repo_paths import ROOT

sys.path.insert(0, str(ROOT))
from reliability import fuzz  # noqa: E402

SECONDS = 25                    # per target; both targets run at once (2 cores)


@pytest.fixture(scope="module")
def bindir():
    return fuzz.build()


def test_fuzz_bounded_pass(bindir):
    results = {}

    def one(t):
        results[t] = fuzz.run(t, bindir, seconds=SECONDS, processes=1)

    threads = [threading.Thread(target=one, args=(t,)) for t in fuzz.TARGETS]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for t in fuzz.TARGETS:
        r = results[t]
        assert r.ok, "fuzz_%s: %s %s\n%s" % (t, r.failures, r.artifacts, r.log_tail)
        assert r.inputs > 1000, (t, r.inputs)     # it really ran (a loaded CI machine is slower)

