"""Sensor models: the tilt encoder, the gimbal angle encoder, the flywheel tachometer.

Each encoder reports floor((angle + offset) * counts_per_rev / 2 pi), counts_per_rev being
4 x the cart file's cycles_per_rev (x4 quadrature decoding): a count changes exactly when
the angle crosses a multiple of 2 pi / counts_per_rev.  The tilt sensor
sees phi through its 80 Hz bandwidth, modelled as a first-order low-pass whose state
(Plant.tilt) the plant integrates with the mechanics; quantization comes after it.
The sensor's zero-trim error is `offset` in the cart file.
"""

import math

TWO_PI = 2.0 * math.pi


def count(angle, counts_per_rev, offset=0.0):
    """Encoder count for an angle in rad."""
    return math.floor((angle + offset) * counts_per_rev / TWO_PI)


def angle_of_count(n, counts_per_rev, offset=0.0):
    """The angle (rad) at which the count becomes n (lower edge of count n)."""
    return n * TWO_PI / counts_per_rev - offset


def quadrature(n):
    """(A, B) channel levels of a x4 quadrature encoder at count n (A leads B going up)."""
    return ((0, 0), (1, 0), (1, 1), (0, 1))[n % 4]


def tilt_cutoff(cart):
    """Corner frequency of the tilt sensor's low-pass, rad/s."""
    return TWO_PI * cart.tilt_bandwidth_hz
