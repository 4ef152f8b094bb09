"""Figures 3-7 of the paper, from the nonlinear model (eq 13-14, 21-22).

Initial state alpha0 = 25 deg, phi0 = 2 deg, at rest, as in section 4.  Two gains are
held at a stable base set and the third varies (Figures 3-5); then the turn rate varies
for the single (Figure 6) and the double gyro (Figure 7).

Base gains for the shipped scaled cart: K_alpha = -0.2 N m/rad, C_alpha = 0.1 N m s/rad
and K_phi = twice the printed bound (32), which the exact test puts inside the stable
window.  Turn rates for Figures 6-7: 0.4 and 1.6 times the single gyro's critical turn
rate from the exact test, at the cart's track speed (0.3 m/s if the cart stands still).
"""

import math
import os

import numpy as np

from ..errors import UsageError
from .dynamics import simulate
from .gains import Gains
from .linear import critical_turn_rate, is_stable

ALPHA0_DEG = 25.0
PHI0_DEG = 2.0


def printed_kphi_bound(cart, C_alpha, psidot=0.0):
    """The right side of (32): C_alpha (k7 g - psidot H)/H."""
    return C_alpha * (cart.k["k7"] * cart.g * math.cos(cart.gamma) - psidot * cart.H) / cart.H


def base_gains(cart, K_alpha=-0.2, C_alpha=0.1):
    return Gains(K_alpha, C_alpha, 2.0 * printed_kphi_bound(cart, C_alpha))


def figure_runs(cart, gains=None, duration=5.0, turn_duration=8.0, dt=0.01, rtol=1e-8):
    """{figure number: dict(title, varied, runs=[dict(label, gains, psidot, sigma, t, X, fell)])}."""
    single = cart.with_(configuration="single")
    double = cart.with_(configuration="double")
    G = gains or base_gains(single)
    if not bool(is_stable(single, G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot)):
        raise UsageError("the base gains (%s) are unstable for %s: choose others" % (G.label(), cart.source))
    x0 = [math.radians(PHI0_DEG), math.radians(ALPHA0_DEG), 0.0, 0.0]
    bound = printed_kphi_bound(single, G.C_alpha)

    def run(c, g, label, psidot=0.0, sigma=0.0, T=duration):
        t, X, fell = simulate(c, g, x0, T, dt=dt, psidot=psidot, sigma=sigma, rtol=rtol, atol=1e-10)
        return dict(label=label, gains=g, psidot=psidot, sigma=sigma, t=t, X=X, fell=fell)

    figs = {}
    Ka = abs(G.K_alpha)
    figs[3] = dict(title="Stability conditions on K_alpha", varied="K_alpha", fixed=G, cart=single, runs=[
        run(single, Gains(+Ka, G.C_alpha, G.K_phi), "K_alpha = %+.3g N m/rad > 0" % Ka),
        run(single, Gains(0.0, G.C_alpha, G.K_phi), "K_alpha = 0 N m/rad"),
        run(single, Gains(-Ka, G.C_alpha, G.K_phi), "K_alpha = %+.3g N m/rad < 0" % -Ka)])
    Ca = abs(G.C_alpha)
    figs[4] = dict(title="Stability conditions on C_alpha", varied="C_alpha", fixed=G, cart=single, runs=[
        run(single, Gains(G.K_alpha, +Ca, G.K_phi), "C_alpha = %+.3g N m s/rad > 0" % Ca),
        run(single, Gains(G.K_alpha, 0.0, G.K_phi), "C_alpha = 0 N m s/rad"),
        run(single, Gains(G.K_alpha, -Ca, G.K_phi), "C_alpha = %+.3g N m s/rad < 0" % -Ca)])
    figs[5] = dict(title="Stability conditions on K_phi (bound (32) = %.4g N m/rad)" % bound,
                   varied="K_phi", fixed=G, cart=single, runs=[
        run(single, Gains(G.K_alpha, G.C_alpha, 2 * bound), "K_phi = 2 x bound = %.4g N m/rad" % (2 * bound)),
        run(single, Gains(G.K_alpha, G.C_alpha, bound), "K_phi = bound = %.4g N m/rad" % bound),
        run(single, Gains(G.K_alpha, G.C_alpha, 0.5 * bound), "K_phi = bound/2 = %.4g N m/rad" % (0.5 * bound))])
    crit, _ = critical_turn_rate(single, G)
    if crit is None:
        raise UsageError("the single gyro has no critical turn rate with gains %s" % G.label())
    sigma = single.sigma if single.sigma else 0.3
    rates = (0.4 * crit, 1.6 * crit)
    for num, c, name in ((6, single, "Single"), (7, double, "Double")):
        figs[num] = dict(title="%s gyroscope, turn rates (critical turn rate of the single gyro %.3g rad/s)"
                         % (name, crit), varied="psidot", fixed=G, cart=c, critical=crit, runs=[
            run(c, G, "psidot = %.3g rad/s" % pd, psidot=pd, sigma=sigma, T=turn_duration) for pd in rates])
    return figs


def plot_figure(num, fig, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    G = fig["fixed"]
    f, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for r in fig["runs"]:
        lab = r["label"] + (" (fell at %.2f s)" % r["fell"] if r["fell"] is not None else "")
        ax1.plot(r["t"], np.degrees(r["X"][:, 1]), label=lab)
        ax2.plot(r["t"], np.degrees(r["X"][:, 0]), label=lab)
    ax1.set_ylabel("gyro precession alpha (deg)")
    ax2.set_ylabel("cart roll phi (deg)")
    ax2.set_xlabel("time (s)")
    for ax in (ax1, ax2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    held = {"K_alpha": "K_alpha = %.4g N m/rad" % G.K_alpha, "C_alpha": "C_alpha = %.4g N m s/rad" % G.C_alpha,
            "K_phi": "K_phi = %.4g N m/rad" % G.K_phi}
    held_text = ", ".join(v for k, v in held.items() if k != fig["varied"])
    if fig["varied"] == "psidot":
        held_text += ", sigma = %.3g m/s" % fig["runs"][0]["sigma"]
    f.suptitle("Figure %d: %s\n%s; %s cart; alpha0 = %g deg, phi0 = %g deg"
               % (num, fig["title"], held_text, fig["cart"].configuration, ALPHA0_DEG, PHI0_DEG), fontsize=9)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


def make_figures(cart, out_dir, gains=None):
    """Write figure3.png .. figure7.png into out_dir; return {number: path} and the runs."""
    os.makedirs(out_dir, exist_ok=True)
    figs = figure_runs(cart, gains)
    paths = {}
    for num, fig in figs.items():
        path = os.path.join(out_dir, "figure%d.png" % num)
        plot_figure(num, fig, path)
        paths[num] = path
    return paths, figs
