"""--duration means the cart's own time in every command: on a cart that runs at
a quarter of real time (the stand-in device with 4 ms ticks, like `sim --pty
--speed 0.25`) `stream --duration 0.5` covers 500 of its ticks, not 125."""

import json
import time

import pytest

SLOW = ("--tick-us", "4000")


def ticks_of(out):
    return [json.loads(l)["tick"] for l in out.splitlines() if l.startswith("{")]


def test_stream_duration_is_cart_time(gyrocart, device):
    d = device(*SLOW)
    t0 = time.monotonic()
    status, out, err = gyrocart("--port", d.port, "--json", "stream", "--duration", "0.5",
                                "--rate", "100")
    wall = time.monotonic() - t0
    assert status == 0, err
    ticks = ticks_of(out)
    assert 480 <= ticks[-1] - ticks[0] <= 500, (ticks[0], ticks[-1])
    assert wall >= 1.9                  # 500 ticks of 4 ms


def test_status_duration_is_cart_time(gyrocart, device):
    d = device(*SLOW)
    t0 = time.monotonic()
    status, out, err = gyrocart("--port", d.port, "--json", "status", "--duration", "0.5")
    assert status == 0, err
    assert time.monotonic() - t0 >= 1.9


def test_plot_duration_is_cart_time(gyrocart, device, tmp_path):
    d = device(*SLOW)
    png = tmp_path / "p.png"
    status, out, err = gyrocart("--port", d.port, "--json", "plot", "--duration", "0.5",
                                "--rate", "100", "--png", png)
    assert status == 0, err
    assert json.loads(out)["samples"] >= 48


def test_stream_progress_only_on_a_terminal(gyrocart, device):
    d = device()
    status, out, err = gyrocart("--port", d.port, "stream", "--count", "90", "--rate", "200")
    assert status == 0, err
    assert "received" not in err.replace("frames received", "")     # no "(40 received, 0 lost)"
    assert err.strip().splitlines()[-1].startswith("gyrocart: 90 frames received")
