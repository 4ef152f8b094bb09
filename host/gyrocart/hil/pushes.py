"""What a scenario adds to the plant and its sensors besides faults: the pushes
(a force on the cart over a time window), Gaussian noise on the encoders, and the
tachometer's edge jitter."""

import math

import numpy as np


class Disturbances:
    """The scenario's pushes: the force (N) at a time, the sum of those active."""

    def __init__(self, disturbances):
        self.dist = [(d["t"], d["t"] + d["duration"], d["force_n"]) for d in disturbances]

    def force(self, tm):
        F_d = 0.0
        dist = self.dist
        for a, b, F in (dist if dist and dist[0][0] <= tm else ()):
            if a <= tm < b:
                F_d += F
        return F_d


class Noise:
    """Gaussian noise on the encoder positions (counts), from the scenario's seed, and
    the tachometer's edges displaced (TachJitter, tach_pulses > 0)."""

    def __init__(self, seed, tilt_counts, gimbal_counts, tach_pulses=0.0):
        self.rng = np.random.default_rng(seed)
        self.n_tilt, self.n_gim = tilt_counts, gimbal_counts
        self.tach = TachJitter(seed, tach_pulses) if tach_pulses else None

    def apply(self, tilt_pts, gim_pts):
        if self.n_tilt and tilt_pts:
            z = self.rng.standard_normal(len(tilt_pts)) * self.n_tilt
            tilt_pts = [(o, p + dz) for (o, p), dz in zip(tilt_pts, z)]
        if self.n_gim and gim_pts:
            z = self.rng.standard_normal(len(gim_pts)) * self.n_gim
            gim_pts = [(o, p + dz) for (o, p), dz in zip(gim_pts, z)]
        return tilt_pts, gim_pts

    def apply_tach(self, wheel_pts):
        """The tachometer's points (pulses) as its displaced edges put them."""
        if self.tach is None or not wheel_pts:
            return wheel_pts
        pos = self.tach.position
        return [(o, pos(p)) for o, p in wheel_pts]


_M64 = (1 << 64) - 1


def _mix64(x):
    """splitmix64's finalizer: a well-mixed 64-bit value of x (deterministic, no state)."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


class TachJitter:
    """The tachometer's edges, each displaced by its own draw, uniform within +-`pulses`
    of a pulse period (0 <= pulses < MAX_PULSES).

    A single-channel tachometer's error is where its edges fall: the code wheel's line
    and pulse-width errors and the comparator's threshold move each edge by a fraction of
    a pulse.  Edge j (the j-th half pulse of the unwrapped position, rising and falling
    alike) lies at j + e_j half pulses, e_j a function of (seed, j) only (splitmix64, not
    the encoders' generator, whose draws stay as they were): the same edge is where it
    was when the wheel comes back over it, a wheel at rest makes no edges, the edges keep
    their order (|e_j| < 1/2 half pulse), and the count up to any instant is the true
    count within one (a window's, within two).  position(u) maps the true position (pulses) to the one whose integer
    half pulses are the displaced edges: linear between them, so the harness, which
    moves linearly between the points it is given and times every edge, puts the edges
    at the step's points where they belong."""

    MAX_PULSES = 0.25

    def __init__(self, seed, pulses):
        if not 0.0 <= pulses < self.MAX_PULSES:
            raise ValueError("tach_pulses: 0 <= pulses < %g, got %g" % (self.MAX_PULSES, pulses))
        self.a = 2.0 * pulses                       # in half pulses
        self.key = _mix64((int(seed) ^ 0x7461636820656467) & _M64)

    def edge(self, j):
        """Edge j's displacement in half pulses, uniform in [-a, a)."""
        u = (_mix64(self.key ^ (j & _M64)) >> 11) * (1.0 / (1 << 53))
        return self.a * (2.0 * u - 1.0)

    def position(self, u):
        v = 2.0 * u
        j = math.floor(v)
        e = self.edge
        lo = j + e(j)
        if v < lo:
            k, hi, lo = j - 1, lo, j - 1 + e(j - 1)
        else:
            hi = j + 1 + e(j + 1)
            k = j
            if v >= hi:
                k, lo, hi = j + 1, hi, j + 2 + e(j + 2)
        return 0.5 * (k + (v - lo) / (hi - lo))
