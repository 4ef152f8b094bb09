"""The libFuzzer targets of tests/firmware/fuzz: build them (`make fuzz`, tests/tests.mk) and run them
bounded by a number of inputs or by time, several processes in parallel, with the
kept corpus (tests/firmware/fuzz/corpus/TARGET) as the start.  Used by the CI pass
(tests/system/reliability/test_fuzz.py) and by `make reliability` (reliability/run.py)."""

import os
import re
import shutil
import subprocess
import tempfile
from dataclasses import dataclass, field

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGETS = ("deframe", "dispatch")
HANG_S = 10                     # one input running this long is a hang
# Longest input per target: deframe 1024 bytes (~10 maximal frames of line bytes),
# dispatch 2048 (up to 32 records of up to 99 bytes are read; longer adds nothing).
MAX_LEN = {"deframe": 1024, "dispatch": 2048}

_DONE = re.compile(rb"Done (\d+) runs in (\d+) second")


@dataclass
class FuzzResult:
    target: str
    inputs: int = 0             # inputs executed (libFuzzer's "Done N runs"), corpus replay included
    seconds: float = 0.0
    processes: int = 0
    failures: list = field(default_factory=list)   # (process, exit code, first report line)
    artifacts: list = field(default_factory=list)  # crash-/timeout-/oom- files written
    corpus_in: int = 0
    log_tail: str = ""

    @property
    def ok(self):
        return not self.failures and not self.artifacts and self.inputs > 0


def build(out="build/fuzz"):
    """Build both targets into OUT (relative to the repository) with make; returns its path."""
    r = subprocess.run(["make", "-s", "--no-print-directory", "fuzz", "FUZZ_BUILD=%s" % out],
                       cwd=ROOT, capture_output=True, text=True)
    if r.returncode:
        raise RuntimeError("make fuzz failed:\n%s%s" % (r.stdout, r.stderr[-4000:]))
    return os.path.join(ROOT, out)


def corpus_dir(target):
    return os.path.join(ROOT, "tests", "firmware", "fuzz", "corpus", target)


def run(target, bindir, runs=None, seconds=None, processes=2, keep_new=None):
    """Fuzz `target` in `processes` parallel processes (seeds 1..n) from a copy of the
    kept corpus; each runs runs/processes inputs or `seconds`.  keep_new: a directory
    the new interesting inputs go to (None: a temporary one, thrown away)."""
    res = FuzzResult(target, processes=processes)
    work = tempfile.mkdtemp(prefix="fuzz-%s-" % target)
    try:
        new = keep_new or os.path.join(work, "new")
        os.makedirs(new, exist_ok=True)
        seeds = corpus_dir(target)
        res.corpus_in = len(os.listdir(seeds))
        procs = []
        for k in range(processes):
            args = [os.path.join(bindir, "fuzz_" + target), new, seeds,
                    "-seed=%d" % (k + 1), "-timeout=%d" % HANG_S, "-rss_limit_mb=2048",
                    "-artifact_prefix=%s/" % work, "-print_final_stats=1",
                    "-max_len=%d" % MAX_LEN.get(target, 4096)]
            if runs is not None:
                args.append("-runs=%d" % (runs // processes))
            if seconds is not None:
                args.append("-max_total_time=%d" % seconds)
            log = open(os.path.join(work, "log%d" % k), "wb+")
            procs.append((subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT), log))
        for k, (p, log) in enumerate(procs):
            rc = p.wait()
            log.seek(0)
            text = log.read()
            log.close()
            m = _DONE.findall(text)
            if m:
                res.inputs += int(m[-1][0])
                res.seconds = max(res.seconds, float(m[-1][1]))
            if rc != 0 or not m:
                lines = [ln for ln in text.decode(errors="replace").splitlines()
                         if "ORACLE" in ln or "ERROR" in ln or "runtime error" in ln]
                res.failures.append((k, rc, lines[0] if lines else "no report"))
                res.log_tail = text[-3000:].decode(errors="replace")
        res.artifacts = sorted(f for f in os.listdir(work)
                               if f.startswith(("crash-", "timeout-", "oom-", "leak-", "slow-unit-")))
        if res.artifacts:
            keep = os.path.join(ROOT, "build", "fuzz", "artifacts")
            os.makedirs(keep, exist_ok=True)
            for f in res.artifacts:
                shutil.copy(os.path.join(work, f), keep)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return res


def merge_into_corpus(target, bindir, new_dir):
    """Keep the inputs of new_dir that add coverage to the kept corpus (libFuzzer -merge=1)."""
    before = len(os.listdir(corpus_dir(target)))
    subprocess.run([os.path.join(bindir, "fuzz_" + target), "-merge=1", corpus_dir(target), new_dir],
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return len(os.listdir(corpus_dir(target))) - before
