"""What a scenario adds to the plant and its sensors besides faults: the pushes
(a force on the cart over a time window) and Gaussian noise on the encoders."""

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
    """Gaussian noise on the encoder positions (counts), from the scenario's seed."""

    def __init__(self, seed, tilt_counts, gimbal_counts):
        self.rng = np.random.default_rng(seed)
        self.n_tilt, self.n_gim = tilt_counts, gimbal_counts

    def apply(self, tilt_pts, gim_pts):
        if self.n_tilt and tilt_pts:
            z = self.rng.standard_normal(len(tilt_pts)) * self.n_tilt
            tilt_pts = [(o, p + dz) for (o, p), dz in zip(tilt_pts, z)]
        if self.n_gim and gim_pts:
            z = self.rng.standard_normal(len(gim_pts)) * self.n_gim
            gim_pts = [(o, p + dz) for (o, p), dz in zip(gim_pts, z)]
        return tilt_pts, gim_pts
