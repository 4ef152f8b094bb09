"""Data at the control tick rate: the firmware's capture (docs/protocol.md, "Capture").

    from gyrocart.device import Cart
    from gyrocart.device.capture import capture
    with Cart(port) as cart:
        d = capture(cart, ["alpha", "gimbal_duty"], ticks=400,
                    during=lambda: cart.motor_test(100, 200))
        d["t"], d["alpha"], d["gimbal_duty"]      # numpy arrays, one entry per record

The firmware records the chosen channels of every `decimate`-th control tick into
the RAM below its stack, from the tick after the request on, and sends them when
asked once the capture has ended; telemetry (at most 200 Hz) goes on meanwhile.
The channels and their units are the firmware's own (CHANNELS, from its message
description: firmware/logic/msg_table.h, capture_record), raw: counts, PWM steps,
rpm.  Errors are gyrocart.device.errors classes, each a one-line message.
"""

import time

import numpy as np

from ..protocol import messages as msg
from .errors import DeviceRefused, DeviceTimeout, ParameterError

CHANNELS = msg.CAPTURE_CHANNELS     # mask bit k = CHANNELS[k]
POLL_S = 0.05                       # between CAPTURE_STATUS requests while recording


def channel_mask(channels):
    """The mask of channel names (ParameterError for an unknown or repeated one)."""
    channels = list(channels)
    if not channels:
        raise ParameterError("capture: no channel asked (choose from %s)" % ", ".join(CHANNELS))
    mask = 0
    for c in channels:
        if c not in CHANNELS:
            raise ParameterError("capture: no channel %r (the firmware records %s)"
                                 % (c, ", ".join(CHANNELS)))
        if mask & (1 << CHANNELS.index(c)):
            raise ParameterError("capture: channel %r asked twice" % c)
        mask |= 1 << CHANNELS.index(c)
    return mask


def capture(cart, channels, ticks, decimate=1, during=None, timeout=None):
    """Record `channels` (names of CHANNELS) for `ticks` control ticks, one record
    every `decimate` ticks (ticks // decimate records, at least 1), and return them:

      {"t": seconds since the first record (float array),
       "tick": the firmware's control tick of each record (int array),
       "period": seconds between records, "first_tick": tick of the first record,
       <channel>: int array per channel asked, raw firmware units}

    `during()`, if given, runs right after the capture has started (e.g. a
    cart.motor_test): the capture then runs to its end, or to the end of a shorter
    one if the cart stops it.  Checked before anything is sent (ParameterError):
    the channels, 1 <= decimate <= 255, and that the records fit the firmware's
    buffer.  Any error or Ctrl-C while recording stops the capture on the cart
    before it propagates, so no capture is left running."""
    mask = channel_mask(channels)
    names = [c for c in CHANNELS if mask >> CHANNELS.index(c) & 1]   # wire order
    if not isinstance(decimate, int) or not 1 <= decimate <= 255:
        raise ParameterError("capture: decimate must be 1..255 (got %r)" % (decimate,))
    records = max(1, int(ticks) // decimate)
    hz = cart.identity().control_hz
    cap = cart.capture_status().capacity
    if records * len(names) > cap:
        raise ParameterError(
            "capture: %d records of %d channels are %d values; the cart's buffer holds %d "
            "(fewer ticks, fewer channels or a larger decimate)"
            % (records, len(names), records * len(names), cap))
    st = cart.capture_start(mask, decimate, records)
    try:
        if during is not None:
            during()
        wait = timeout if timeout is not None else records * decimate / hz * 4 + 2.0
        end = time.monotonic() + wait
        while st.state == msg.CAPTURE_RUNNING:
            if time.monotonic() > end:
                raise DeviceTimeout("capture: still recording after %.1f s (%d of %d records; "
                                    "a simulation paced below real time needs a longer timeout)"
                                    % (wait, st.count, records))
            time.sleep(POLL_S)
            st = cart.capture_status()
    except BaseException:
        try:
            cart.capture_stop()
        except Exception:       # the original error is the one to report
            pass
        raise
    if st.mask != mask or st.decimate != decimate:
        raise DeviceRefused("capture: the cart's capture is not the one started (mask 0x%02x, "
                            "decimate %d): another program on the link?" % (st.mask, st.decimate))
    n = st.count
    vals = np.array(cart.capture_values(n * len(names)), dtype=np.int64).reshape(n, len(names))
    tick = st.first_tick + decimate * np.arange(n, dtype=np.int64)
    out = {"tick": tick, "t": (tick - st.first_tick) / float(hz), "period": decimate / float(hz),
           "first_tick": st.first_tick}
    for k, name in enumerate(names):
        out[name] = vals[:, k]
    return out
