"""Each run's seed and parameter values.

Run i's seed is a function of the campaign's seed and i alone (numpy's SeedSequence), and
its values a function of its seed alone: the recorded seed reproduces the run, whatever
else the campaign holds, in whichever order the runs were made.  The same seed is the
scenario's noise seed in that run.
"""

import math

import numpy as np

SEED_BITS = 63                   # a scenario seed is 0 .. 2^63 - 1
MAX_REDRAWS = 1000               # a truncated normal is drawn again until it is inside


def run_seed(campaign_seed, index):
    s = np.random.SeedSequence([int(campaign_seed), int(index)]).generate_state(2, np.uint32)
    return int((int(s[0]) << 32 | int(s[1])) & ((1 << SEED_BITS) - 1))


def _draw(rng, d):
    if d.kind == "fixed":
        return d.a
    if d.kind == "uniform":
        return float(rng.uniform(d.a, d.b))
    for _ in range(MAX_REDRAWS):
        v = float(rng.normal(d.a, d.b))
        if d.low <= v <= d.high:
            return v
    # a window far in a tail: its nearer edge (the file's check keeps the mean inside)
    return min(max(d.a, d.low), d.high)


def draw(params, seed):
    """{param name: value} of the run with this seed; one generator, the params in order."""
    rng = np.random.default_rng(seed)
    return {p.name: _draw(rng, p.dist) for p in params}


def nominal(params):
    """The centre of each distribution (a fixed value, a normal's mean, a uniform's middle)."""
    return {p.name: p.dist.a if p.dist.kind != "uniform" else 0.5 * (p.dist.a + p.dist.b)
            for p in params}


def finite(values):
    return all(math.isfinite(v) for v in values.values())
