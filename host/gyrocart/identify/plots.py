"""One figure per experiment: the recorded counts against the fitted model's, and the
residual (matplotlib off-screen, PNG files, as the project's other plots)."""

import os

import numpy as np

from ..errors import OutputFileError


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, path):
    try:
        fig.savefig(path, dpi=90)
    except OSError as exc:
        raise OutputFileError("--plot: cannot write %s: %s" % (path, exc.strerror)) from None
    finally:
        plt.close(fig)
    return path


def gimbal_figure(path, prior, segments, curves, result):
    """All pulses one after another (a gap between), the angle in degrees."""
    plt = _plt()
    fig, (ax, axr) = plt.subplots(2, 1, sharex=True, figsize=(10, 6),
                                  gridspec_kw=dict(height_ratios=(3, 1)))
    deg = 360.0 / prior.gimbal_cpr
    t0 = 0.0
    for i, ((model, meas), s) in enumerate(zip(curves, segments)):
        t = t0 + np.arange(meas.size) * 1e-3
        ax.plot(t, meas * deg, color="C0", lw=1.2, label="recorded" if i == 0 else None)
        ax.plot(t, model * deg, color="C3", lw=0.9, ls="--", label="fitted model" if i == 0 else None)
        axr.plot(t, meas - model, color="C2", lw=0.6)
        t0 = t[-1] + 0.05
    ax.set_ylabel("gimbal angle alpha [deg]")
    axr.set_ylabel("residual [counts]")
    axr.set_xlabel("time [s] (the pulses one after another)")
    v, s = result.values, result.sigma
    ax.set_title("gimbal experiment: k5 = %.4g +- %.2g kg m^2, K_t = %.4g +- %.2g N m/A, "
                 "tau_c = %.3g +- %.2g N m" % (v["k5"], s["k5"], v["K_t"], s["K_t"], v["tau_c"], s["tau_c"]),
                 fontsize=9)
    ax.legend(loc="upper right")
    for a in (ax, axr):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(plt, fig, path)


def flywheel_figure(path, prior, rec, model, result):
    """The wheel speed (from the count's differences) and the count's residual."""
    plt = _plt()
    fig, (ax, axr) = plt.subplots(2, 1, sharex=True, figsize=(10, 6),
                                  gridspec_kw=dict(height_ratios=(3, 1)))
    t = np.asarray(rec["ticks"], dtype=float) * 1e-3
    meas = np.asarray(rec["count"], dtype=float)
    from .flywheel import edges_per_rev
    rpm = 60.0 / edges_per_rev(prior)

    def speed(c):
        return np.diff(c) / np.diff(t) * rpm
    tm = 0.5 * (t[1:] + t[:-1])
    ax.plot(tm, speed(meas), color="C0", lw=1.0, label="recorded (count differences)")
    ax.plot(tm, speed(model), color="C3", lw=1.0, ls="--", label="fitted model")
    axr.plot(t, meas - model, color="C2", lw=0.6)
    ax.set_ylabel("flywheel speed [rpm]")
    axr.set_ylabel("residual [counts]")
    axr.set_xlabel("time [s]")
    v, s = result.values, result.sigma
    ax.set_title("flywheel experiment: I_G33 = %.4g +- %.2g kg m^2, K_t = %.4g +- %.2g, "
                 "b_m = %.3g +- %.2g, tau_c = %.3g +- %.2g" % (
                     v["I_G33"], s["I_G33"], v["K_t"], s["K_t"], v["b_m"], s["b_m"], v["tau_c"],
                     s["tau_c"]), fontsize=9)
    ax.legend(loc="upper right")
    for a in (ax, axr):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(plt, fig, path)


def body_figure(path, prior, curves, result):
    """All m2 steps one after another: the tilt and the gimbal angle, recorded against the
    fitted model's, and both residuals in counts."""
    plt = _plt()
    fig, (ax, axa, axr) = plt.subplots(3, 1, sharex=True, figsize=(10, 8),
                                       gridspec_kw=dict(height_ratios=(2, 2, 1)))
    tdeg, adeg = 360.0 / prior.tilt_cpr, 360.0 / prior.gimbal_cpr
    t0 = 0.0
    for i, ((tm, tr), (am, ar)) in enumerate(curves):
        t = t0 + np.arange(tr.size) * 1e-3
        ax.plot(t, (tr - result.phi_zero) * tdeg, color="C0", lw=1.0, label="recorded" if i == 0 else None)
        ax.plot(t, (tm - result.phi_zero) * tdeg, color="C3", lw=0.9, ls="--",
                label="fitted model (open loop, recorded duty)" if i == 0 else None)
        axa.plot(t, ar * adeg, color="C0", lw=1.0)
        axa.plot(t, am * adeg, color="C3", lw=0.9, ls="--")
        axr.plot(t, tr - tm, color="C2", lw=0.6, label="tilt" if i == 0 else None)
        axr.plot(t, ar - am, color="C4", lw=0.6, label="gimbal" if i == 0 else None)
        t0 = t[-1] + 0.03
    ax.set_ylabel("tilt phi [deg]")
    axa.set_ylabel("gimbal alpha [deg]")
    axr.set_ylabel("residual [counts]")
    axr.set_xlabel("time [s] (the m2 steps one after another)")
    v, s = result.values, result.sigma
    ax.set_title("body experiment: J = %.4g +- %.2g kg m^2, k7 g = %.4g +- %.2g N m"
                 % (v["J"], s["J"], v["k7g"], s["k7g"]), fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    axr.legend(loc="upper right", fontsize=8)
    for a in (ax, axa, axr):
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    return _save(plt, fig, path)


def plot_dir(path):
    """--plot DIR exists (made if missing) and is writable."""
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise OutputFileError("--plot %s: cannot make the directory: %s" % (path, exc.strerror)) from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise OutputFileError("--plot %s: cannot write in it" % path)
    return path


