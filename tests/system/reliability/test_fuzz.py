"""Protocol fuzzing, the CI pass: both protocol fuzz targets (raw bytes into the deframer; valid
frames around fuzzed payloads into the dispatcher) under ASan and UBSan for a bounded
time, from the kept corpus.  Any crash, hang (> 10 s for one input), sanitizer report
or oracle failure (tests/fuzz/*.c) fails the test; `make reliability` runs 10^6 inputs."""

import os
import sys
import threading

import pytest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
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

