"""The tool against a simulated cart that runs slower or faster than real time
(`gyrocart sim --pty --speed X`), and what the sim reports when it ends.

- At --speed 0.1 a telemetry frame at 10 Hz comes once a wall second: the stream
  judges silence on the cart's own clock and waits, instead of calling the
  stream stopped ("turned off by someone else?").
- The summary printed when a --pty session ends gives the state the firmware is
  in at the end, also when nothing streamed since it changed by itself (SPINUP ->
  READY once the flywheel is up).
"""

import json
import os
import select
import signal
import subprocess
import sys
import time

import pytest


def start_sim(tmp_path, speed, *extra):
    proc = subprocess.Popen([sys.executable, "-m", "gyrocart", "sim", "--pty", "--speed", str(speed),
                             "--eeprom", str(tmp_path / "eeprom.bin")] + list(extra),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=str(tmp_path), start_new_session=True)
    ready, _, _ = select.select([proc.stdout], [], [], 60)
    line = proc.stdout.readline().strip() if ready else ""
    if not line.startswith("/dev/"):
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("`gyrocart sim --pty` did not print a pty path first (got %r)" % line)
    return proc, line


def stop_sim(proc):
    """SIGTERM (a clean end, as Ctrl-C); (stdout after the pty path, stderr)."""
    proc.terminate()
    try:
        return proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise


# The slow cart's replies come late by the wall clock, later still on a loaded machine: more
# resends of a longer wait than the default 0.1 s x 4, yet short enough that the stream's
# wall-clock wait for a frame (5 periods of 0.1 s + the timeout = 0.8 s) stays below the
# 1 s between frames at 0.1x, so the silence is diagnosed on the cart's clock as meant.
SLOW_LINK = ["--timeout", "0.3", "--retries", "6"]


def test_a_slow_cart_streams_at_its_own_pace(gyrocart, tmp_path):
    proc, port = start_sim(tmp_path, 0.1)
    try:
        t0 = time.monotonic()
        status, out, err = gyrocart("--port", port, *SLOW_LINK, "--json", "stream", "--count", "3", "--rate", "10")
        assert status == 0, err
        ticks = [json.loads(x)["tick"] for x in out.splitlines()]
        assert len(ticks) == 3 and all(b - a == 100 for a, b in zip(ticks, ticks[1:]))
        assert time.monotonic() - t0 > 1.5            # 0.2 s of the cart's time at 0.1x
    finally:
        stop_sim(proc)


def test_the_summary_gives_the_state_at_the_end(gyrocart, tmp_path):
    proc, port = start_sim(tmp_path, 4, "spinup", "--json")        # the flywheel at rest
    try:
        status, out, err = gyrocart("--port", port, *SLOW_LINK, "--json", "arm", "--no-wait")
        assert status == 0 and json.loads(out)["state_name"] == "SPINUP", (out, err)
        # READY by itself after ~5 s of the cart's time: 8 s of the wall clock is 32 s of
        # it at --speed 4, and more than 5 s on a machine too busy to keep half that pace
        time.sleep(8.0)
        # nothing streamed since the ARM reply said SPINUP
    finally:
        out, err = stop_sim(proc)
    summary = json.loads(out[out.index("{"):])
    assert summary["final_state"] == "READY", (out, err)
