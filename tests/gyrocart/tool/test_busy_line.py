"""A busy line after the handshake: another program starts a false frame (sync, LEN 96)
on the cart's line once the tool is connected, and keeps it alive with one byte every
30 ms, so the cart's receiver never reaches its 50 ms idle timeout and takes each
request for the rest of that frame.  The tool resynchronizes before every resend, not
only the handshake's, and the request gets its reply; when no reply comes at all the
message names a busy line as a possible cause."""

import os
import threading
import time

import pytest

from gyrocart.device import Cart
from gyrocart.device.errors import DeviceTimeout


def start_trickle(port):
    other = os.open(port, os.O_WRONLY | os.O_NOCTTY)
    stop = threading.Event()

    def trickle():
        while not stop.is_set():
            os.write(other, b"\x00")
            time.sleep(0.03)
    os.write(other, b"\xa5\x5a\x60\x01\x07")
    t = threading.Thread(target=trickle, daemon=True)
    t.start()

    def end():
        stop.set()
        t.join()
        os.close(other)
    return end


def test_a_trickle_after_connecting_does_not_stall_a_request(device):
    d = device()
    with Cart(d.port) as cart:
        up = cart.status().uptime
        end = start_trickle(d.port)
        try:
            time.sleep(0.1)
            st = cart.status()          # 4 attempts of 100 ms: the false frame lasts ~3 s
            got = cart.get(["m2"])
        finally:
            end()
    assert st.uptime > up and got == {"m2": 0}


def test_no_reply_after_connecting_names_a_busy_line(device):
    d = device("--die-on", "10")
    with Cart(d.port, retries=1) as cart:
        with pytest.raises(DeviceTimeout, match="busy line"):
            cart.params()
