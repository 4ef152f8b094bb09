"""A new telemetry stream yields only its own samples, never the last frames of an
earlier stream that arrived while requests waited for their replies.

Against the firmware's own dispatcher behind a pty (pty_device.c): a first stream at
200 Hz is left running a while unread, so frames queue on the line before its stop
request; they arrive with the stop's reply and were kept by the Cart for whichever
stream came next.  The cart is then armed and a second stream opened: every sample
of it must be from after the arm.  A stale pre-ARM sample at the head of a stream
once ended a "wait while SPINUP" loop at once (test_bringup_sim's MOTOR_TEST test
failing at random with "flywheel did not reach READY").
"""

import time

from gyrocart.device import Cart


def test_a_new_stream_starts_with_its_own_samples(device):
    d = device()
    with Cart(d.port, timeout=0.5) as cart:
        with cart.stream(200) as s:
            first = list(s.samples(count=5))
            assert [x.state for x in first] == [0] * 5
            time.sleep(0.2)            # about 40 frames sent meanwhile, none read yet
        assert cart.arm() == 1
        armed_at = cart.status().uptime
        with cart.stream(50) as s:
            xs = list(s.samples(count=5))
        assert [x.state for x in xs] == [1] * 5, [(x.tick, x.state) for x in xs]
        assert xs[0].tick >= armed_at and xs[0].tick > first[-1].tick + 100
