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
    from .cart import load_cart
    from .dynamics import make_rhs
    from .gains import Gains
    from .linear import is_stable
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

    rng = np.random.default_rng(1)
    Ka = -rng.uniform(0, 2, n_gains)
    Ca = rng.uniform(0, 0.5, n_gains)
    Kp = rng.uniform(0, 10, n_gains)
    dt = _best(lambda n: is_stable(cart, Ka, Ca, Kp), n_gains)
    out["gain_sets_per_s"] = n_gains / dt
    return out


if __name__ == "__main__":
    for k, v in run().items():
        print("%-28s %.4g" % (k, v))
