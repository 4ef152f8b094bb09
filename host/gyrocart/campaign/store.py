"""The result table: one CSV row per finished run, appended as it arrives.

Each row is written whole and flushed, so an interrupted campaign leaves its finished
runs on disk (a half-written last line, if the process died inside a write, is dropped
when the table is read back).  campaign.json beside it records the campaign (its
files' hash, the mode, the columns): --resume refuses a table of another campaign.
"""

import csv
import json
import math
import os

from ..errors import InputFileError, UsageError

TABLE = "results.csv"
META = "campaign.json"


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    if isinstance(v, bool):
        return int(v)
    return v


class Store:
    def __init__(self, out_dir, columns, meta, resume):
        self.dir = out_dir
        self.path = os.path.join(out_dir, TABLE)
        self.meta_path = os.path.join(out_dir, META)
        self.columns = list(columns)
        self.done = {}
        if check(out_dir, meta, resume):
            self.done = {int(r["index"]): r for r in read_rows(self.path)}
            self._rewrite()        # drops a half-written last line
        else:
            with open(self.meta_path, "w") as f:
                json.dump(meta, f, indent=1)
            with open(self.path, "w", newline="") as f:
                csv.writer(f).writerow(self.columns)
        self.f = open(self.path, "a", newline="")
        self.w = csv.DictWriter(self.f, self.columns, extrasaction="ignore")

    def _rewrite(self):
        tmp = self.path + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, self.columns, extrasaction="ignore")
            w.writeheader()
            for i in sorted(self.done):
                w.writerow(self.done[i])
        os.replace(tmp, self.path)

    def add(self, row):
        self.w.writerow({k: _cell(row.get(k)) for k in self.columns})
        self.f.flush()
        self.done[int(row["index"])] = row

    def close(self):
        self.f.close()


def check(out_dir, meta, resume):
    """True if out_dir holds this campaign's table to resume, False if it holds none;
    a table there without --resume, or of another campaign, is a UsageError."""
    path = os.path.join(out_dir, TABLE)
    if not os.path.exists(path):
        return False
    if not resume:
        raise UsageError("%s exists: --resume to continue that campaign, or another --out" % path)
    meta_path = os.path.join(out_dir, META)
    try:
        with open(meta_path) as f:
            old = json.load(f)
    except (OSError, ValueError):
        raise InputFileError("%s: missing or unreadable: cannot resume" % meta_path) from None
    for k in ("hash", "mode", "columns"):
        if old.get(k) != meta.get(k):
            raise UsageError("--resume: %s is of another campaign (its %s differs): use another --out"
                             % (path, k))
    return True


def read_rows(path):
    """The complete rows of a result table (a last line cut short is left out)."""
    with open(path, newline="") as f:
        text = f.read()
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith("\n"):
        lines = lines[:-1]
    rows = list(csv.DictReader(lines))
    n = len(rows[0]) if rows else 0
    return [r for r in rows if None not in r and len(r) == n and all(v is not None for v in r.values())]
