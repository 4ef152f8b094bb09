"""The bench of the capture tests: a batch HIL run (gyrocart.hil.Runner, lockstep, so
the same scenario gives the same run bit for bit) in which requests go to the firmware
at chosen simulated times, a capture among them, and its values are read back over
the simulated line (CAPTURE_READ, one request per frame's transmit time) once it has
ended; the run's own rows are the HIL's record of the same ticks.
"""

import os

import numpy as np

from repo_paths import ROOT
from gyrocart.hil.harness import repo_root
from gyrocart.hil.phaselock import F_CPU
from gyrocart.hil.runner import Runner
from gyrocart.hil.scenario import load_scenario
from gyrocart.protocol import messages as msg

ELF = os.path.join(str(ROOT), "firmware", "build", "gyrocart.elf")
READ_EVERY_S = 0.006      # a CAPTURE_READ reply is 102 bytes: 4.5 ms at 250 kBd as simavr sends them
PWM_STEPS = 800           # PWM_TOP + 1: the HIL's bridge duty is the high time over this


def scenario(name, **changes):
    scn = load_scenario(name, repo_root())
    return scn.with_(**changes) if changes else scn


def run(scn, events, capture_at=None, mask=0, decimate=1, records=0, duration=None):
    """Run `scn`; `events` [(t, MsgType, payload)] are sent at scenario time t, and with
    capture_at a CAPTURE of (mask, decimate, records) then, read back after it ends.
    Returns (result, captured) with captured = {"start": CaptureStatus of the start,
    "status": CaptureStatus once it has ended (count, first_tick), "values": the i16
    values read, "replies": [(t, parsed reply)]} (None without)."""
    reads = []
    queue = sorted(events + ([(capture_at, msg.MsgType.CAPTURE, bytes((mask, decimate)) +
                                records.to_bytes(2, "little"))] if capture_at is not None else []),
                   key=lambda e: e[0])
    if capture_at is not None:
        n_values = records * bin(mask).count("1")
        t_read = capture_at + (records * decimate + 20) / 1000.0
        queue.append((t_read - READ_EVERY_S, msg.MsgType.CAPTURE_STATUS, b""))   # first_tick, count
        for k, first in enumerate(range(0, n_values, 46)):
            queue.append((t_read + k * READ_EVERY_S, msg.MsgType.CAPTURE_READ, first.to_bytes(2, "little")))
        queue.sort(key=lambda e: e[0])
        reads = queue
    runner = None

    def hook(step_i, h):
        t = (h.ideal - runner.origin) / F_CPU
        while queue and queue[0][0] <= t:
            _, mtype, payload = queue.pop(0)
            runner.request(mtype, payload)

    runner = Runner(scn, ELF, pause_hook=hook, duration=duration)
    res = runner.run()
    assert not queue, "requests not sent before the run ended: %s" % queue[:3]
    if capture_at is None:
        return res, None
    replies = [(t, msg.parse_reply(fr)) for t, fr in res.replies if fr.type & 0x7F in
               (msg.MsgType.CAPTURE, msg.MsgType.CAPTURE_STATUS, msg.MsgType.CAPTURE_READ)]
    starts = [r for _, r in replies if isinstance(r, msg.CaptureStatus)]
    data = [r for _, r in replies if isinstance(r, msg.CaptureData)]
    values = []
    for d in data:
        assert d.status == msg.Status.OK and d.first == len(values), (d.status, d.first, len(values))
        values.extend(d.values)
    del reads
    return res, {"start": starts[0] if starts else None, "status": starts[-1] if starts else None,
                 "values": values, "replies": replies}


def records(cap, mask):
    """{channel: int array} of the values read, in the mask's channels."""
    names = [c for k, c in enumerate(msg.CAPTURE_CHANNELS) if mask >> k & 1]
    v = np.array(cap["values"], dtype=np.int64).reshape(-1, len(names))
    return {c: v[:, k] for k, c in enumerate(names)}


def rows_by_tick(res):
    """The run's rows and {firmware tick: row index} (the row whose step holds that
    tick's sensor snapshot)."""
    R = res.rows
    return R, {int(t): i for i, t in enumerate(R["fw_tick"]) if t >= 0}


def bridge_duty(R, i, which="gimbal"):
    """The signed duty the HIL's bridge saw in row i, in PWM steps, 0 when braked (the
    firmware's brake) - as the firmware counts it: the HIL measures the PWM high time,
    OCR + 1 timer counts in fast PWM, so a duty d != 0 shows as |d| + 1 steps."""
    cmd = float(R[which + "_cmd"][i]) * PWM_STEPS
    if bool(R[which + "_brake"][i]) or cmd == 0:
        return 0
    s = 1 if cmd > 0 else -1
    return s * (int(round(abs(cmd))) - 1)
