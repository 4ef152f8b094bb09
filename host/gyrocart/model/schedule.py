"""Gains scheduled on the flywheel speed, checked densely by the exact test.

The closed loop depends on the flywheel through H = Omega I_G33 only, so a gain set is
a function of the speed: stable over some range of speeds, well damped over a smaller
one.  Here:

  stable_speed_range(cart, gains)   the speeds (rpm) at which a fixed gain set passes the
                                    exact Routh-Hurwitz test (linear.is_stable), as
                                    intervals, edges found by bisection to 0.1 rpm
  margins(cart, gains_at, rpms)     least damping ratio and largest real part of the
                                    closed-loop poles at each speed
  interpolate(points, rpm)          the gains the firmware holds at a measured speed:
                                    LINEAR between neighbouring points, clamped to the
                                    end points outside them (firmware/logic/schedule.h)
  check_schedule(cart, points, ...) the dense check: every `step_rpm` between the lowest
                                    and highest speed, and exactly at every point
  design_schedule(cart, ...)        LQR gains at each point (the same Bryson weights at
                                    every speed, each point's search started from its
                                    faster neighbour's gains), points added where the
                                    dense check fails, up to `max_points`

The requirement is stated as: at every speed in [rpm_lo, rpm_hi] every closed-loop pole
has damping ratio >= zeta and real part <= -decay (1/s): a stability margin, not only
stability.  Linear interpolation of the gains in the firmware's units is the same as in
SI units: the conversion (tool/model_link.scales_for) is affine in each gain.
"""

import math

import numpy as np

from ..errors import UsageError
from ..protocol.messages import SCHED_MIN_SPAN_RPM
from ..protocol.schedule_table import MAX_POINTS
from .gains import Gains, as_gains
from .linear import damping, is_stable, poles

RPM = 30.0 / math.pi          # rpm per rad/s
MAX_POINTS_FIRMWARE = MAX_POINTS   # points the firmware's table holds (param_table.h, sched_n)
MIN_SPAN_RPM = SCHED_MIN_SPAN_RPM   # the firmware needs neighbouring points this far apart


def at_speed(cart, rpm):
    """The cart with the flywheel at `rpm` (relative to the cage)."""
    return cart.with_(Omega=float(rpm) / RPM)


def _stable_at(cart, G, rpm, psidot):
    c = at_speed(cart, rpm)
    return bool(is_stable(c, G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot, psidot))


def stable_speed_range(cart, gains, rpm_lo=0.0, rpm_hi=None, psidot=0.0, step_rpm=10.0, tol_rpm=0.1):
    """Intervals [(lo, hi), ...] of flywheel speed (rpm) in [rpm_lo, rpm_hi] (default up
    to twice the cart file's speed) where `gains` pass the exact test.  The grid finds the
    intervals, bisection puts each inner edge within tol_rpm (an edge at rpm_lo or rpm_hi
    means the gains are stable out to the end of the range searched)."""
    G = as_gains(gains)
    if rpm_hi is None:
        rpm_hi = 2.0 * cart.Omega * RPM
    if not rpm_hi > rpm_lo >= 0:
        raise UsageError("need 0 <= rpm_lo < rpm_hi")
    grid = np.unique(np.append(np.arange(rpm_lo, rpm_hi, step_rpm), rpm_hi))
    ok = np.array([_stable_at(cart, G, r, psidot) for r in grid])

    def edge(good, bad):
        while abs(bad - good) > tol_rpm:
            mid = 0.5 * (good + bad)
            if _stable_at(cart, G, mid, psidot):
                good = mid
            else:
                bad = mid
        return float(good)

    out = []
    i = 0
    n = len(grid)
    while i < n:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and ok[j + 1]:
            j += 1
        lo = float(grid[i]) if i == 0 else edge(grid[i], grid[i - 1])
        hi = float(grid[j]) if j == n - 1 else edge(grid[j], grid[j + 1])
        out.append((lo, hi))
        i = j + 1
    return out


def _sorted_points(points):
    pts = [(float(r), as_gains(g)) for r, g in points]
    if not pts:
        raise UsageError("a schedule needs at least one point")
    for (r0, _), (r1, _) in zip(pts, pts[1:]):
        if not r1 > r0:
            raise UsageError("schedule speeds must be strictly increasing (%g then %g rpm)" % (r0, r1))
    return pts


def interpolate(points, rpm):
    """Gains at `rpm` from points [(rpm_i, Gains), ...] (increasing): linear between the
    neighbours, the end point's gains outside (what the firmware does)."""
    pts = _sorted_points(points)
    if rpm <= pts[0][0]:
        return pts[0][1]
    if rpm >= pts[-1][0]:
        return pts[-1][1]
    for (r0, g0), (r1, g1) in zip(pts, pts[1:]):
        if r0 <= rpm < r1:
            f = (rpm - r0) / (r1 - r0)
            return Gains(*[a + f * (b - a) for a, b in zip(
                (g0.K_alpha, g0.C_alpha, g0.K_phi, g0.K_phidot), (g1.K_alpha, g1.C_alpha, g1.K_phi, g1.K_phidot))])
    raise AssertionError("unreachable")


def margins(cart, gains_at, rpms, psidot=0.0):
    """(least damping ratio, largest real part 1/s, stable by the exact test) at each
    speed; gains_at(rpm) -> Gains (a fixed set: lambda r: G)."""
    zeta, re, st = [], [], []
    for r in rpms:
        G = as_gains(gains_at(r))
        c = at_speed(cart, r)
        p = poles(c, G, psidot)
        zeta.append(float(np.min(damping(p))))
        re.append(float(np.max(p.real)))
        st.append(bool(is_stable(c, G.K_alpha, G.C_alpha, G.K_phi, G.K_phidot, psidot)))
    return np.array(zeta), np.array(re), np.array(st)


MAX_SPEEDS = 100000        # of one dense check (the default 5 rpm over 2000..5000: 600)


def dense_speeds(rpm_lo, rpm_hi, step_rpm, extra=()):
    """The check's grid: every step_rpm from rpm_lo, rpm_hi itself and the `extra` speeds.
    At most MAX_SPEEDS of them: a step so small that the grid would not fit in memory, or
    take days to check, is a UsageError naming --step-rpm."""
    if (rpm_hi - rpm_lo) / step_rpm > MAX_SPEEDS:
        raise UsageError("--step-rpm %g over %g .. %g rpm would check %d speeds, more than %d: "
                         "give a larger step" % (step_rpm, rpm_lo, rpm_hi,
                                                 (rpm_hi - rpm_lo) / step_rpm, MAX_SPEEDS))
    g = np.arange(rpm_lo, rpm_hi, step_rpm)
    return np.unique(np.concatenate([g, [rpm_lo, rpm_hi], [e for e in extra if rpm_lo <= e <= rpm_hi]]))


def check_schedule(cart, points, rpm_lo=None, rpm_hi=None, zeta=0.25, decay=0.5, step_rpm=5.0, psidot=0.0):
    """The dense check of a schedule (interpolated as the firmware does) over [rpm_lo,
    rpm_hi] (default: its lowest to its highest point).  Returns a dict: ok, the worst
    damping and real part and where, and the failing speed intervals."""
    pts = _sorted_points(points)
    lo = pts[0][0] if rpm_lo is None else float(rpm_lo)
    hi = pts[-1][0] if rpm_hi is None else float(rpm_hi)
    if not hi >= lo:
        raise UsageError("need rpm_lo <= rpm_hi")
    rpms = dense_speeds(lo, hi, step_rpm, [r for r, _ in pts]) if hi > lo else np.array([lo])
    z, re, st = margins(cart, lambda r: interpolate(pts, r), rpms, psidot)
    good = st & (z >= zeta) & (re <= -decay)
    bad = []
    i = 0
    while i < len(rpms):
        if good[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(rpms) and not good[j + 1]:
            j += 1
        bad.append((float(rpms[i]), float(rpms[j])))
        i = j + 1
    iz, ir = int(np.argmin(z)), int(np.argmax(re))
    return dict(ok=bool(np.all(good)), rpm_lo=lo, rpm_hi=hi, step_rpm=step_rpm, zeta_required=zeta,
                decay_required=decay, speeds_checked=int(len(rpms)), stable_everywhere=bool(np.all(st)),
                min_damping=float(z[iz]), min_damping_rpm=float(rpms[iz]),
                max_real=float(re[ir]), max_real_rpm=float(rpms[ir]), failing=bad,
                rpm=rpms, damping=z, real=re, stable=st)


CONTINUATION_STEP_RPM = 250.0   # walk this far at a time from a neighbour's design
# The schedule's points keep alpha weighted at 30 deg (its command's default): `design`'s
# 10 deg (design.DEFAULT_MAX, for the friction) misses the damping required at 2000 rpm.
SCHEDULE_MAX = dict(alpha=math.radians(30.0))


def design_point(cart, rpm, maxima=None, start=None, psidot=0.0):
    """LQR gains (three, as the firmware's default law) at one flywheel speed.  start:
    (rpm, Gains) of a designed neighbour; the search walks from there in steps of
    CONTINUATION_STEP_RPM, each started from the last (the default starting points of
    design.lqr fail at low speeds, and a neighbour's gains far away may be unstable)."""
    from .design import lqr
    maxima = dict(SCHEDULE_MAX, **{k: v for k, v in (maxima or {}).items() if v is not None})
    path = [float(rpm)]
    G = None
    if start is not None:
        r0, G = float(start[0]), as_gains(start[1])
        n = int(math.ceil(abs(r0 - rpm) / CONTINUATION_STEP_RPM))
        path = list(np.linspace(r0, rpm, n + 1)[1:]) if n else [float(rpm)]
    for r in path:
        try:
            G = as_gains(lqr(at_speed(cart, r), maxima, False, psidot, start=G)["gains"])
        except UsageError as exc:
            raise UsageError("no gains at %g rpm: %s" % (r, exc)) from None
    return G


def _point_ok(cart, rpm, G, zeta, decay, psidot):
    z, re, st = margins(cart, lambda r: G, [rpm], psidot)
    return bool(st[0] and z[0] >= zeta and re[0] <= -decay), float(z[0]), float(re[0])


def design_schedule(cart, rpm_lo, rpm_hi=None, zeta=0.25, decay=0.5, max_points=MAX_POINTS_FIRMWARE,
                    n_start=2, maxima=None, step_rpm=5.0, psidot=0.0, refine=True):
    """A schedule [(rpm, Gains), ...] from rpm_lo (the arming speed) to rpm_hi (default:
    the cart file's speed) meeting damping >= zeta and real parts <= -decay at every
    speed, checked densely.  Starts from n_start evenly spaced points; while the dense
    check fails (and refine) the segment holding the worst failing speed is split at its
    middle, up to max_points.  Returns dict(points, check, ok, history); ok False (with
    the check saying where it fails) if max_points do not suffice or refine is off."""
    if rpm_hi is None:
        rpm_hi = cart.Omega * RPM
    rpm_lo, rpm_hi = float(rpm_lo), float(rpm_hi)
    if not rpm_hi > rpm_lo > 0:
        raise UsageError("need 0 < arming speed < top speed (got %g, %g rpm)" % (rpm_lo, rpm_hi))
    if not 1 <= n_start <= max_points:
        raise UsageError("need 1 <= starting points <= max points")
    if n_start == 1:
        speeds = [rpm_hi]
    else:
        speeds = [float(round(x)) for x in np.linspace(rpm_lo, rpm_hi, n_start)]   # whole rpm: firmware
    if n_start >= 2 and (rpm_hi - rpm_lo) / (n_start - 1) < MIN_SPAN_RPM:
        raise UsageError("points would be closer than %d rpm: fewer points or a wider range" % MIN_SPAN_RPM)
    designed = {}

    def gains_at(r):
        # continuation from the nearest faster point already designed (or the top)
        if r in designed:
            return designed[r]
        faster = sorted(s for s in designed if s > r)
        start = (faster[0], designed[faster[0]]) if faster else None
        designed[r] = design_point(cart, r, maxima, start, psidot)
        return designed[r]

    for r in sorted(speeds, reverse=True):
        gains_at(r)
    history = []
    while True:
        pts = [(r, gains_at(r)) for r in sorted(speeds)]
        for r, G in pts:
            ok, z, re = _point_ok(cart, r, G, zeta, decay, psidot)
            if not ok:
                raise UsageError("the design at %g rpm itself misses the requirement (damping %.3f, "
                                 "real part %.3g 1/s): ask for less, or raise the arming speed" % (r, z, re))
        chk = check_schedule(cart, pts, rpm_lo, rpm_hi, zeta, decay, step_rpm, psidot)
        history.append(dict(speeds=[r for r, _ in pts], ok=chk["ok"], min_damping=chk["min_damping"],
                            max_real=chk["max_real"]))
        if chk["ok"] or not refine or len(speeds) >= max_points:
            break
        # split the segment holding the worst failure (by damping shortfall, then real
        # part); a failure outside the points adds the end of the range there
        z, re, rp = chk["damping"], chk["real"], chk["rpm"]
        short = np.maximum(zeta - z, 0) + np.maximum(re + decay, 0) + (~chk["stable"])
        worst = float(rp[int(np.argmax(short))])
        s = sorted(speeds)
        if worst < s[0]:
            new, faster = rpm_lo, s[0]
        elif worst > s[-1]:
            new, faster = rpm_hi, None
        else:
            k = max(i for i in range(len(s) - 1) if s[i] <= worst)
            new, faster = float(round(0.5 * (s[k] + s[k + 1]))), s[k + 1]
        if min(abs(new - x) for x in s) < MIN_SPAN_RPM:
            break
        speeds.append(new)
        designed[new] = design_point(cart, new, maxima, None if faster is None else (faster, designed[faster]),
                                     psidot)
    return dict(points=pts, check=chk, ok=chk["ok"], history=history, rpm_lo=rpm_lo, rpm_hi=rpm_hi,
                zeta=zeta, decay=decay)


def hold_floor(cart, points, psidot=0.0):
    """Below the lowest point the firmware holds its gains: the lowest speed (rpm) down to
    which they stay stable (the lower edge of their stable interval holding that point).
    The supervisor's second threshold (wheel_sag) must keep the cart above it."""
    pts = _sorted_points(points)
    r0, G0 = pts[0]
    for lo, hi in stable_speed_range(cart, G0, 0.0, r0 + 1.0, psidot):
        if lo <= r0 <= hi:
            return lo
    return None


def plot(cart, path, fixed, schedule_points, rpm_lo, rpm_hi, zeta, decay, step_rpm=10.0, psidot=0.0,
         fixed_label="fixed gains"):
    """PNG: least damping and largest real part against speed, fixed gains vs schedule."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    span = rpm_hi - rpm_lo
    rpms = dense_speeds(max(1.0, rpm_lo - 0.25 * span), rpm_hi + 0.1 * span, step_rpm)
    zf, rf, _ = margins(cart, lambda r: fixed, rpms, psidot)
    zs, rs, _ = margins(cart, lambda r: interpolate(schedule_points, r), rpms, psidot)
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
    for ax, yf, ys, req, name in ((a1, zf, zs, zeta, "least damping ratio"),
                                  (a2, rf, rs, -decay, "largest real part (1/s)")):
        ax.plot(rpms, yf, label=fixed_label)
        ax.plot(rpms, ys, label="schedule (%d points, linear)" % len(schedule_points))
        ax.axhline(req, color="k", ls="--", lw=0.8, label="requirement")
        ax.axvspan(rpm_lo, rpm_hi, color="0.9", zorder=0)
        for r, _ in schedule_points:
            ax.axvline(r, color="C1", ls=":", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(True, alpha=0.3)
    a2.axhline(0.0, color="r", lw=0.8)
    lo_y = max(-10.0, min(np.min(rf), np.min(rs)) - 0.5)
    a2.set_ylim(lo_y, max(1.0, min(5.0, np.max(rf) + 0.5)))
    a1.set_ylim(max(-1.0, min(np.min(zf), np.min(zs)) - 0.05), 1.05)
    a1.legend(fontsize=8)
    a2.set_xlabel("flywheel speed (rpm)")
    import os
    fig.suptitle("%s: closed loop against flywheel speed (shaded: arming to top speed)"
                 % os.path.basename(cart.source), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
