"""`model analyze` with the disturbance observer in the linearized loop (describing.loop,
observerclamp.py): the friction limit cycle it predicts checked against the nonlinear plant
(closedloop.run: motors, friction, 1 ms hold, quantized encoders, 40 Hz rate filter, the
observer as the firmware runs it) on the shipped cart and three others, with a weak observer
(low bandwidth, a limit that clamps, a model that is not the plant's); "none" (or a cycle
inside the rest criterion) exactly where the plant comes to rest."""

import dataclasses
import json
import math

import numpy as np
import pytest

from gyrocart.cli import main
from gyrocart.model import closedloop
from gyrocart.model.cart import load_cart
from gyrocart.model.compensation import Compensation, DisturbanceObserver
from gyrocart.model.describing import loop, loop_stability, observer_model, predict, summary_line
from gyrocart.model.designcheck import REST_ALPHA_DEG, REST_FROM_S, REST_PHI_DEG
from gyrocart.model.gains import Gains

NEW = Gains(-0.31145, 0.048773, 2.90987)           # the firmware's default gains
X0 = [math.radians(2.0), math.radians(25.0), 0.0, 0.0]
TOLERANCE = 0.25
SHIPPED = load_cart(None)


def cart(tau_c=1.0, omega_c=None, **body):
    c = SHIPPED
    gm = c.gimbal_motor
    gm = dataclasses.replace(gm, tau_c=gm.tau_c * tau_c, omega_c=gm.omega_c if omega_c is None else omega_c)
    return c.with_(gimbal_motor=gm, **body)


# the three other carts: friction, and inertias with friction; the observer's model (obs_k5,
# obs_cm, obs_h) on the last two stays the shipped cart's, as a cart with the firmware's
# default parameters would have it
CARTS = {
    "shipped": (dict(), False),
    "friction 2x": (dict(tau_c=2.0), False),
    "roll inertia 1.5x, friction 0.5x, shipped model": (dict(I_B11=0.018, tau_c=0.5), True),
    "cage inertia 2x, friction 1.5x, shipped model": (dict(I_C22=1.4e-3, tau_c=1.5), True),
}


class _ModelObserver:
    """The firmware's observer with a model (k5, C_m, H) of another cart: closedloop's addon."""

    def __init__(self, model, comp):
        self.obs = DisturbanceObserver(model, comp.observer_hz, comp.observer_max, 1e-3, 40.0)

    def torque(self, k, meas):
        return self.obs.torque(meas["phidot"], meas["alphadot"], meas["M_applied"])


def plant(c, comp, model=None, duration=20.0, start=5.0):
    """The plant's motion: phi, alpha half ranges (deg) and alpha's period from `start` on, and
    the rest criterion's verdict (from REST_FROM_S on |phi|, |alpha| below the criterion)."""
    addon = None
    if model is not None:
        addon, comp = _ModelObserver(model, comp), dataclasses.replace(comp, observer_hz=0)
    r = closedloop.run(c, NEW, X0, duration, sensors=True, rate_cutoff_hz=40, comp=comp, addon=addon)
    assert r["fell"] is None
    X = np.degrees(r["X"])
    late = r["t"] >= start
    half = 0.5 * (X[late].max(axis=0) - X[late].min(axis=0))
    a = X[late, 1] - 0.5 * (X[late, 1].max() + X[late, 1].min())
    up = np.nonzero((a[:-1] < 0) & (a[1:] >= 0))[0]
    period = float(np.mean(np.diff(r["t"][late][up]))) if len(up) >= 2 else math.nan
    rest = r["t"] >= REST_FROM_S
    mx = np.max(np.abs(X[rest, :2]), axis=0)
    return dict(phi=half[0], alpha=half[1], period=period,
                at_rest=bool(mx[0] < REST_PHI_DEG and mx[1] < REST_ALPHA_DEG))


def _run(name, comp):
    body, shipped_model = CARTS[name]
    c = cart(**body)
    model = SHIPPED if shipped_model else None
    return predict(c, NEW, comp, observer_cart=model), plant(c, comp, model)


# (cart, observer): a weak observer leaves a cycle, predicted within 25 %
CYCLES = [
    ("shipped", Compensation(observer_hz=5)),
    ("shipped", Compensation(observer_hz=20)),     # phi +-0.094 deg predicted, the plant's 0.11: at the criterion's edge
    ("shipped", Compensation(observer_hz=160, observer_max=0.005)),    # the limit clamps: a quarter of the friction
    ("friction 2x", Compensation(observer_hz=5)),
    ("friction 2x", Compensation(observer_hz=20)),
    ("roll inertia 1.5x, friction 0.5x, shipped model", Compensation(observer_hz=5)),
    ("cage inertia 2x, friction 1.5x, shipped model", Compensation(observer_hz=20)),
]


@pytest.mark.parametrize("name, comp", CYCLES, ids=["%s, %g Hz, %g N m" % (n, c.observer_hz, c.observer_max)
                                                   for n, c in CYCLES])
def test_weak_observer_cycle_matches_the_plant(name, comp):
    pr, m = _run(name, comp)
    assert pr["verdict"] == "cycle", pr["observer"]
    lc = pr["limit_cycle"]
    assert not m["at_rest"]
    for what, p, q in (("phi", lc["phi_amplitude_deg"], m["phi"]), ("alpha", lc["alpha_amplitude_deg"], m["alpha"]),
                       ("period", lc["period"], m["period"])):
        assert abs(p - q) <= TOLERANCE * q, "%s: %s predicted %.4g, plant %.4g" % (name, what, p, q)
    if comp.observer_max < 0.01:
        assert lc["observer_clamped"] and lc["observer_peak"] == pytest.approx(comp.observer_max)


# the firmware's observer (160 Hz, 0.2 N m): at rest by the rest criterion on every cart, and
# the prediction says so (none, or a cycle inside the criterion at a few encoder counts)
@pytest.mark.parametrize("name", list(CARTS))
def test_default_observer_rests_as_predicted(name):
    pr, m = _run(name, Compensation(observer_hz=160, observer_max=0.2))
    assert m["at_rest"]
    assert pr["verdict"] in ("none", "cycle")
    if pr["verdict"] == "cycle":
        lc = pr["limit_cycle"]
        assert lc["inside_rest_criterion"] and lc["near_resolution"]


def test_the_clamp_ends_the_cycle_where_the_plant_with_fine_encoders_rests():
    """Shipped cart, 160 Hz: the clamp's cycle, followed from limit 0, ends at 0.45 of the gimbal
    friction.  The plant with 16x finer encoders cycles below it (as predicted, within 25 %) and
    rests above; with the real encoders it still cycles above it (the one-count steps of the
    rates, G dr ~ 0.2 N m in the observer's estimate, keep it in the clamp; quantization is not
    in the loop): there the prediction is "none" and wrong, as docs/model.md says."""
    Tc = SHIPPED.gimbal_motor.N * SHIPPED.gimbal_motor.tau_c
    fine = SHIPPED.with_(gimbal_cpr=16 * SHIPPED.gimbal_cpr, tilt_cpr=16 * SHIPPED.tilt_cpr)
    below, above = Compensation(observer_hz=160, observer_max=0.4 * Tc), Compensation(observer_hz=160, observer_max=0.5 * Tc)
    pr = predict(SHIPPED, NEW, above)
    assert pr["verdict"] == "none"
    assert 0.4 * Tc < pr["observer"]["clamp_cycle_ends_at"] < 0.5 * Tc
    assert plant(fine, above)["at_rest"] and not plant(SHIPPED, above)["at_rest"]
    lc = predict(SHIPPED, NEW, below)["limit_cycle"]
    m = plant(fine, below)
    for what, p, q in (("phi", lc["phi_amplitude_deg"], m["phi"]), ("alpha", lc["alpha_amplitude_deg"], m["alpha"]),
                       ("period", lc["period"], m["period"])):
        assert abs(p - q) <= TOLERANCE * q, "%s predicted %.4g, plant (fine encoders) %.4g" % (what, p, q)


def test_observer_off_loop_unchanged():
    """With observer_hz 0 the loop is the 9-state loop of before, to the bit."""
    c = cart(tau_c=2.0)
    for comp in (None, Compensation(), Compensation(dither=0.1), Compensation(observer_max=0.05)):
        lp = loop(c, NEW, comp, 1e-3, 40.0)
        assert lp["A"].shape == (9, 9) and lp["observer"] is None and lp["B_obs"] is None
    pr = predict(c, NEW, Compensation(observer_max=0.05))
    assert pr["observer"] is None


def test_observer_model_in_discrete_time():
    """The filter's time constant and effective k5 from the firmware's a and G: k5 for a slow
    observer, 0.58 k5 at 160 Hz; the loop's steady state: f_hat is the torque the model does not
    explain (a constant torque at the gimbal held: f_hat equals it)."""
    c = SHIPPED
    slow = observer_model(c, Compensation(observer_hz=1))
    fast = observer_model(c, Compensation(observer_hz=160))
    assert slow["k5_eff"] == pytest.approx(c.k["k5"], rel=4e-3)
    assert fast["k5_eff"] / c.k["k5"] == pytest.approx(0.58, abs=0.005)
    a = 1.0 - math.exp(-2.0 * math.pi * 160e-3)
    assert fast["tau"] == pytest.approx(1e-3 * (1.0 - a) / a)
    lp = loop(c, NEW, Compensation(observer_hz=160), 1e-3, 40.0)
    x = np.linalg.solve(lp["A"], -lp["B"] * 0.01)      # steady state under +0.01 N m at the gimbal
    assert x[lp["observer"]["row"]] == pytest.approx(-0.01, rel=1e-9)


def test_loop_stability_includes_the_observer():
    """The loop's poles change with the observer; its margins say how far its model's k5 may be
    off; a 500 Hz observer (the Nyquist rate) is nearly unstable in the loop."""
    off = loop_stability(SHIPPED, NEW, None)
    on = loop_stability(SHIPPED, NEW, Compensation(observer_hz=160))
    assert off["stable"] and on["stable"] and off["observer"] is None
    assert len(on["poles"]) == len(off["poles"]) + 2
    lo, hi = on["observer"]["k5_margin"]
    assert 0.1 < lo < 0.5 and 3.0 < hi < 10.0
    assert on["gain_margins"]["K_alpha"][0] is None
    nyq = loop_stability(SHIPPED, NEW, Compensation(observer_hz=500))
    assert nyq["stable"] and nyq["min_damping"] < 0.05 < on["min_damping"]


G_ARGS = ["--K-alpha", "-0.31145", "--C-alpha", "0.048773", "--K-phi", "2.90987"]


def test_analyze_shows_the_observer(capsys):
    assert main(["model", "analyze", "--observer-hz", "160"] + G_ARGS) in (0, None)
    out = capsys.readouterr().out
    assert "not modelled" not in out and "not in the linearized loop" not in out
    assert "friction limit cycle (describing function): none" in out
    assert "loop through the actuator" in out and "disturbance observer 160 Hz" in out
    assert "the observer's model k5 may be scaled by" in out
    assert main(["model", "analyze", "--json", "--observer-hz", "5"] + G_ARGS) in (0, None)
    an = json.loads(capsys.readouterr().out)
    fc = an["friction_cycle"]
    assert fc["verdict"] == "cycle" and fc["observer"]["hz"] == 5 and fc["limit_cycle"]["observer_peak"] > 0
    assert an["loop"]["observer"]["hz"] == 5 and an["loop"]["stable"]
    assert "disturbance observer 5 Hz" in "; ".join(fc["included"])


def test_summary_line_marks_a_cycle_inside_the_rest_criterion():
    pr = predict(cart(tau_c=2.0), NEW, Compensation(observer_hz=160))
    assert pr["verdict"] == "cycle" and pr["limit_cycle"]["inside_rest_criterion"]
    assert summary_line(pr).endswith("(inside the rest criterion)")


def test_a_limit_of_zero_is_the_loop_without_the_observer():
    """The observer clamped to nothing leaves the cycle of the loop without it, to 1e-6."""
    off = predict(SHIPPED, NEW, None)["limit_cycle"]
    zero = predict(SHIPPED, NEW, Compensation(observer_hz=160, observer_max=0.0))["limit_cycle"]
    assert zero["observer_clamped"] and zero["observer_peak"] == 0.0
    for k in ("phi_amplitude_deg", "alpha_amplitude_deg", "period"):
        assert zero[k] == pytest.approx(off[k], rel=1e-6)
