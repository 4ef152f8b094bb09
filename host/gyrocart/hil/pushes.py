"""What a scenario adds to the plant and its sensors besides faults: the pushes
(a force on the cart over a time window), Gaussian noise on the encoders, and every
sensor's edge jitter."""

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
    each sensor's edges displaced (EdgeJitter: tilt_edge, gimbal_edge in counts,
    tach_edge in pulses; 0 is none)."""

    def __init__(self, seed, tilt_counts, gimbal_counts, tilt_edge=0.0, gimbal_edge=0.0, tach_edge=0.0):
        self.rng = np.random.default_rng(seed)
        self.n_tilt, self.n_gim = tilt_counts, gimbal_counts
        self.jitter = [EdgeJitter(seed, w, per, salt) if w else None
                       for w, per, salt in ((tilt_edge, 1, SALT_TILT), (gimbal_edge, 1, SALT_GIMBAL),
                                            (tach_edge, 2, SALT_TACH))]
        self.edges_on = any(j is not None for j in self.jitter)

    @classmethod
    def from_scenario(cls, seed, noise):
        g = noise.get
        return cls(seed, noise["tilt_counts"], noise["gimbal_counts"], g("tilt_edge_counts", 0.0),
                   g("gimbal_edge_counts", 0.0), g("tach_edge_pulses", 0.0))

    def apply(self, tilt_pts, gim_pts):
        if self.n_tilt and tilt_pts:
            z = self.rng.standard_normal(len(tilt_pts)) * self.n_tilt
            tilt_pts = [(o, p + dz) for (o, p), dz in zip(tilt_pts, z)]
        if self.n_gim and gim_pts:
            z = self.rng.standard_normal(len(gim_pts)) * self.n_gim
            gim_pts = [(o, p + dz) for (o, p), dz in zip(gim_pts, z)]
        return tilt_pts, gim_pts

    def apply_edges(self, tilt_pts, gim_pts, wheel_pts):
        """The three sensors' points (tilt and gimbal in states, the tach in pulses) as
        their displaced edges put them."""
        if not self.edges_on:
            return tilt_pts, gim_pts, wheel_pts
        return tuple(pts if j is None or not pts else [(o, j.position(p)) for o, p in pts]
                     for j, pts in zip(self.jitter, (tilt_pts, gim_pts, wheel_pts)))


_M64 = (1 << 64) - 1
SALT_TILT, SALT_GIMBAL, SALT_TACH = 0x74696C74, 0x67696D62, 0x74616368     # one draw per sensor


def _mix64(x):
    """splitmix64's finalizer: a well-mixed 64-bit value of x (deterministic, no state)."""
    x = (x + 0x9E3779B97F4A7C15) & _M64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _M64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _M64
    return x ^ (x >> 31)


class EdgeJitter:
    """A sensor's edges, each displaced by its own draw, uniform within +-`width` (in the
    sensor's unit: x4 counts of an encoder, pulses of the tachometer), 0 <= width <
    max_width(per_unit); the edges lie at every 1/per_unit of the unit (a quadrature
    state per count; the tachometer's rising and falling edge per pulse: 2).

    An incremental encoder's error is where its edges fall: the code wheel's line and
    pulse-width errors and the comparator's threshold move each edge by a fraction of a
    state.  Edge j (the j-th of the unwrapped position) lies at j + e_j edge spacings,
    e_j a function of (seed, sensor, j) only (splitmix64, not the Gaussian noise's
    generator, whose draws stay as they were): the same edge is where it was when the
    sensor comes back over it, a sensor at rest makes no edges (no chatter), the edges
    keep their order (|e_j| < 1/2 spacing), and the count up to any instant is the true
    count within one (a window's, within two).  position(u) maps the true position to the
    one whose edges are the displaced ones: linear between them, so the harness, which
    moves linearly between the points it is given and times every edge, puts the edges
    at the step's points where they belong."""

    def __init__(self, seed, width, per_unit=1, salt=SALT_TACH):
        if not 0.0 <= width < max_width(per_unit):
            raise ValueError("edge jitter: 0 <= width < %g, got %g" % (max_width(per_unit), width))
        self.per = float(per_unit)
        self.a = width * per_unit                   # in edge spacings
        self.key = _mix64((int(seed) ^ (salt << 32) ^ 0x6564676521) & _M64)

    def edge(self, j):
        """Edge j's displacement in edge spacings, uniform in [-a, a)."""
        u = (_mix64(self.key ^ (j & _M64)) >> 11) * (1.0 / (1 << 53))
        return self.a * (2.0 * u - 1.0)

    def position(self, u):
        v = self.per * u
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
        return (k + (v - lo) / (hi - lo)) / self.per


def max_width(per_unit):
    """The largest edge jitter (exclusive) that keeps the edges in order: half a spacing."""
    return 0.5 / per_unit
