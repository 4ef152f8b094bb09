"""The recorder: one row per step, in memory (all, or a ring of the latest) and on disk.

A batch run keeps all its rows (results.py computes the criteria over them).  A
paced session may run for hours: it keeps a ring of its latest `keep` rows, in
preallocated arrays (memory does not grow with the session's length), and
streams every row to a CSV file when given one (`stream`), in the format
outputs.write_csv writes.
"""

import csv

import numpy as np

COLUMNS = ("t", "phi", "tilt", "alpha", "phidot", "alphadot", "omega_rpm", "gimbal_cmd", "gimbal_brake",
           "wheel_cmd", "wheel_brake", "F_d", "state", "tilt_count", "gimbal_count", "fw_tilt",
           "fw_gimbal", "fw_tick", "led")
# fw_tick: the control tick whose sensor snapshot fell in this step: the firmware's
# tick_in.tick at the step's end, which the tick interrupt sets just before its snapshot

# each column's type in a ring (as numpy infers it from a run's values)
DTYPES = dict.fromkeys(COLUMNS, np.int64)
DTYPES.update(dict.fromkeys(("t", "phi", "tilt", "alpha", "phidot", "alphadot", "omega_rpm", "gimbal_cmd",
                             "wheel_cmd", "F_d"), np.float64))
DTYPES.update(dict.fromkeys(("gimbal_brake", "wheel_brake", "led"), np.bool_))
FLOAT = tuple(DTYPES[c] is np.float64 for c in COLUMNS)

CHUNK = 1024                  # rows converted at a time into a ring

UNITS = {"t": "s", "phi": "rad", "tilt": "rad", "alpha": "rad", "phidot": "rad/s", "alphadot": "rad/s",
         "omega_rpm": "rpm", "gimbal_cmd": "duty", "wheel_cmd": "duty", "F_d": "N"}


def csv_header():
    return ["%s[%s]" % (c, UNITS[c]) if c in UNITS else c for c in COLUMNS]


def csv_row(row, floats=FLOAT):
    """A row's CSV cells: floats as repr (exact), the rest as integers."""
    return [repr(float(v)) if f else int(v) for v, f in zip(row, floats)]


class Recorder:
    """Rows in COLUMNS order.  keep: None (all rows) or the number of latest rows kept;
    stream: None or a path that receives every row as CSV while the run goes on."""

    def __init__(self, keep=None, stream=None):
        self.keep = keep
        self.n = 0                # rows recorded
        if keep is None:
            self._rows = []
        else:
            if keep < 1:
                raise ValueError("keep must be at least 1 row")
            self._ring = [np.zeros(keep, DTYPES[c]) for c in COLUMNS]
            # rows go into the arrays a chunk at a time (one conversion per column: a
            # row's 19 scalar stores cost ten times a list append)
            self._pending = []
            self._chunk = min(CHUNK, keep)
        self._file = None
        if stream is not None:
            self._file = open(stream, "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(csv_header())

    def add(self, row):
        """Record one row (a tuple in COLUMNS order)."""
        if self.keep is None:
            self._rows.append(row)
        else:
            self._pending.append(row)
            if len(self._pending) >= self._chunk:
                self._flush(self.n + 1)
        if self._file is not None:
            self._csv.writerow(csv_row(row))
        self.n += 1

    def add_columns(self, cols):
        """Record many rows at once: cols, one sequence per column in COLUMNS order, all of
        one length (the C loop's chunk of steps)."""
        k = len(cols[0])
        if self.keep is None:
            self._rows.extend(zip(*cols))
        else:
            self._flush(self.n)          # the single rows before these, in order
            m = min(k, self.keep)        # a ring keeps the latest `keep` of them
            idx = np.arange(self.n + k - m, self.n + k) % self.keep
            for ring, col in zip(self._ring, cols):
                ring[idx] = np.asarray(col[k - m:], ring.dtype)
        if self._file is not None:
            for row in zip(*cols):
                self._csv.writerow(csv_row(row))
        self.n += k

    def _flush(self, n):
        """The pending rows, the last of which is row n - 1, into the ring."""
        p, self._pending = self._pending, []
        if not p:
            return
        idx = (np.arange(n - len(p), n)) % self.keep
        for col, vals in zip(self._ring, zip(*p)):
            col[idx] = np.asarray(vals, col.dtype)

    def close(self):
        if self._file is not None:
            self._file.close()
            self._file = None

    def rows(self):
        """{column: numpy array} of the rows kept, oldest first."""
        if self.keep is None:
            cols = list(zip(*self._rows)) if self._rows else [()] * len(COLUMNS)
            return {c: np.asarray(v) for c, v in zip(COLUMNS, cols)}
        self._flush(self.n)
        k = min(self.n, self.keep)
        start = (self.n - k) % self.keep
        order = (np.arange(k) + start) % self.keep
        return {c: col[order] for c, col in zip(COLUMNS, self._ring)}
