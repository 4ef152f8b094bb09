"""Telemetry logs: CSV whose comment header records the firmware and every
parameter value in force when the log started.

    # gyrocart log
    # fw_version=v0.3-2-g1a2b3c4
    # build_id=0x1A2B3C4D
    # table_hash=0xBEEF
    # control_hz=1000
    # rate_hz=100
    # started=2026-12-13T17:02:11Z
    # param k_alpha=-0.078613281 duty/count
    time_s,seq,tick,phi,alpha,...
    0.000,17,52011,3,-12,...
    # end received=2999 lost=1

time_s is the cart's own clock (tick / control_hz from the first sample).
"""

import csv
import datetime

import numpy as np

from ..errors import InputFileError
from .params import format_value
from .records import CHANNEL_NAMES

COLUMNS = ("time_s", "seq") + CHANNEL_NAMES


class LogWriter:
    """Writes one log; `write(sample)` per Telemetry, `close(received, lost)`."""

    def __init__(self, f, identity, table, raws, rate_hz, extra=None):
        self.f = f
        self.control_hz = identity.control_hz or 1000
        self._t0 = None
        stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
        head = ["gyrocart log", "fw_version=%s" % identity.fw_version,
                "build_id=0x%08X" % identity.build_id, "table_hash=0x%04X" % identity.table_hash,
                "control_hz=%d" % identity.control_hz, "rate_hz=%d" % rate_hz,
                "started=%s" % stamp]
        for key, value in (extra or {}).items():
            head.append("%s=%s" % (key, value))
        head += ["param %s=%s %s" % (p.name, format_value(p, raw), p.unit)
                 for p, raw in zip(table, raws)]
        f.write("".join("# %s\n" % h for h in head))
        self._csv = csv.writer(f, lineterminator="\n")
        self._csv.writerow(COLUMNS)

    def write(self, s):
        if self._t0 is None:
            self._t0 = s.tick
        t = (s.tick - self._t0) / self.control_hz
        self._csv.writerow(["%.4f" % t, s.seq] + [getattr(s, c) for c in CHANNEL_NAMES])

    def close(self, received, lost, note=None):
        self.f.write("# end received=%d lost=%d%s\n" % (received, lost,
                                                         " " + note if note else ""))
        self.f.flush()


def read_log(path):
    """(meta {key: text}, params {name: float}, data {column: numpy array})."""
    meta, params, rows, header = {}, {}, [], None
    try:
        with open(path, newline="") as f:
            for lineno, line in enumerate(f, 1):
                line = line.rstrip("\n")
                if line.startswith("#"):
                    body = line[1:].strip()
                    if body.startswith("param "):
                        name, _, rest = body[6:].partition("=")
                        params[name] = float(rest.split()[0])
                    elif body.startswith("end "):
                        for item in body[4:].split():
                            k, _, v = item.partition("=")
                            meta[k] = v
                    elif "=" in body:
                        k, _, v = body.partition("=")
                        meta[k] = v
                elif header is None:
                    header = line.split(",")
                elif line:
                    rows.append([float(x) for x in line.split(",")])
    except OSError as exc:
        raise InputFileError("cannot read log %s: %s" % (path, exc.strerror)) from None
    except (ValueError, IndexError):
        raise InputFileError("%s line %d: not a gyrocart log" % (path, lineno)) from None
    if header is None or "fw_version" not in meta or "time_s" not in header:
        raise InputFileError("%s is not a gyrocart log (no header)" % path)
    if any(len(r) != len(header) for r in rows):
        raise InputFileError("%s: rows of different lengths" % path)
    arr = np.array(rows, dtype=float).reshape(-1, len(header))
    return meta, params, {name: arr[:, i] for i, name in enumerate(header)}
