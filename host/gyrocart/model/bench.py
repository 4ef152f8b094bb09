"""Benchmarks of the model's hot paths.  run() returns a dict and prints nothing."""

import math
import time

import numpy as np


def _best(fn, n, repeat=3):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, time.perf_counter() - t0)
    return best


def run(cart=None, n_rhs=20000, n_steps=5000, n_gains=100000):
    """Measured figures: RHS evaluations per second and microseconds per evaluation (single,
    double gyro), Plant steps (1 ms, one RK4 step) per second, gain sets per second through
    the exact test (Routh-Hurwitz) and through the eigenvalues.  Best of a few repeats."""
    from .cart import load_cart
    from .dynamics import make_rhs
    from .gains import Gains
    from .linear import is_stable, poles_many
    from .plant import Plant
    cart = cart or load_cart()
    G = Gains(-0.2, 0.1, 2.67)
    out = {}
    x = [0.03, 0.2, 0.1, -0.5]
    for conf in ("single", "double"):
        f = make_rhs(cart.with_(configuration=conf), G, psidot=0.3, sigma=0.3)

        def loop(n, f=f):
            for _ in range(n):
                f(0.0, x)
        dt = _best(loop, n_rhs)
        out["rhs_%s_per_s" % conf] = n_rhs / dt
        out["rhs_%s_us" % conf] = dt / n_rhs * 1e6

    p = Plant(cart, phi=0.01)

    def steps(n):
        for _ in range(n):
            p.step(1e-3, 0.05, False, 0.95, False)
    dt = _best(steps, n_steps)
    out["plant_steps_per_s"] = n_steps / dt
    out["plant_step_us"] = dt / n_steps * 1e6
    out["plant_realtime_factor_1ms"] = (n_steps * 1e-3) / dt
    n_e = len(p.edges("tach"))          # about 33 tachometer counts per 1 ms at 5000 rpm
    dt = _best(lambda n: [p.edges("tach") for _ in range(n)], 500)
    out["tach_edges_per_step"] = n_e
    out["edge_time_us"] = dt / 500 / max(n_e, 1) * 1e6

    rng = np.random.default_rng(1)
    Ka = -rng.uniform(0, 2, n_gains)
    Ca = rng.uniform(0, 0.5, n_gains)
    Kp = rng.uniform(0, 10, n_gains)
    dt = _best(lambda n: is_stable(cart, Ka, Ca, Kp), n_gains)
    out["gain_sets_per_s"] = n_gains / dt
    dt = _best(lambda n: poles_many(cart, Ka, Ca, Kp), n_gains, repeat=1)
    out["gain_sets_with_poles_per_s"] = n_gains / dt
    return out


if __name__ == "__main__":
    for k, v in run().items():
        print("%-28s %.4g" % (k, v))
