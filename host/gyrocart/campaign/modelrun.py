"""A model-only run: the nonlinear plant with the firmware's fixed-point law (model.fwlaw).

What the HIL's firmware does every 1 ms tick, without the MCU: the encoders' counts (the
cart file's scales and zero errors, the scenario's noise), the angles as angles.c forms
them (the tilt referenced at its index, the gimbal at its power-up count, the signs and
trim of the parameters), the rate filters and law in the firmware's integers with its
gimbal friction compensation (the scenario's [compensation], else the firmware's
defaults; the dither starts at release, the first balancing tick, as in cart.c), the
duty on the gimbal bridge for the whole next tick, and the supervisor's two limits (|phi| at
phi_limit: FALLEN; |alpha| beyond alpha_limit: FAULT), which end the run.  The flywheel
is held at its speed by closedloop.run's proportional loop around the feed-forward duty,
not by the firmware's flywheel loop.  The cart starts released at the scenario's initial
state and balancing (no boot, hold or spin-up); pushes are the scenario's.  For screening:
the HIL run of the same sample is the reference (docs/campaign.md).
"""

import math

import numpy as np

from ..hil.coupling import Encoders
from ..hil.pushes import Disturbances
from ..model import fwlaw
from ..model.motor import duty_for_torque

DT = 1e-3
WHEEL_GAIN = 0.05              # closedloop.run's flywheel speed loop (duty per rad/s)
LAW_PARAMS = ("k_alpha", "c_alpha", "k_phi", "k_phidot", "m2", "rate_cutoff", "duty_max",
              "gmotor_sign") + fwlaw.FRICTION_PARAMS + fwlaw.OBSERVER_PARAMS
ANGLE_PARAMS = ("tilt_sign", "tilt_trim", "gimbal_sign", "phi_limit", "alpha_limit")


def _plant(cart, ini, omega0):
    from ..hil.runner import c_plant_available
    if c_plant_available():
        from ..model.cplant import CPlant as P
    else:
        from ..model.plant import Plant as P
    return P(cart, phi=ini["phi"], alpha=ini["alpha"], phidot=ini["phidot"], alphadot=ini["alphadot"],
             Omega=omega0)


def run(scn, table, cart=None, duration=None):
    """dict(t, phi, alpha (rad, numpy arrays from t = 0), final_state, fall_time)."""
    cart = scn.make_cart() if cart is None else cart
    fwp = scn.firmware["params"]
    p = {n: fwp.get(n, table[n].default) for n in LAW_PARAMS + ANGLE_PARAMS}
    ctl_law = fwlaw.Law.from_params(p)
    enc = Encoders(cart)
    ini = scn.initial
    omega0 = cart.Omega if ini["flywheel"] == "at_speed" and ini["flywheel_rpm"] < 0 else (
        ini["flywheel_rpm"] * math.pi / 30 if ini["flywheel"] == "at_speed" else 0.0)
    plant = _plant(cart, ini, omega0)
    dist = Disturbances(scn.disturbances)
    rng = np.random.default_rng(scn.seed)
    n_tilt, n_gim = scn.noise["tilt_counts"], scn.noise["gimbal_counts"]
    gzero = math.floor(enc.gimbal(0.0))        # the gimbal's count at power-up (upright, centred)
    tref = 0                                   # the tilt's count at its index (the upright)
    ts, gs, trim = p["tilt_sign"], p["gimbal_sign"], p["tilt_trim"]
    wm, br = cart.wheel_motor, cart.bridge
    W = cart.Omega
    hold = duty_for_torque(wm.b_m * W + wm.tau_c, W, wm, br)
    ground = math.radians(scn.plant["ground_deg"])
    duration = scn.duration if duration is None else duration
    n = int(round(duration / DT))
    phi_rec = np.empty(n + 1)
    alpha_rec = np.empty(n + 1)
    phi_rec[0], alpha_rec[0] = plant.phi, plant.alpha
    top1 = fwlaw.DUTY_TOP + 1

    def angles():
        t_pos, g_pos = enc.tilt(plant.tilt), enc.gimbal(plant.alpha)
        if n_tilt:
            t_pos += rng.standard_normal() * n_tilt
        if n_gim:
            g_pos += rng.standard_normal() * n_gim
        phi_c = fwlaw.wrap16(ts * (math.floor(t_pos) - tref) + trim)
        alpha_c = fwlaw.wrap16(gs * (math.floor(g_pos) - gzero))
        return phi_c, alpha_c

    ctl = fwlaw.Controller(ctl_law, *angles())
    state, fell = "BALANCING", None
    k = 0
    for k in range(n):
        phi_c, alpha_c = angles()
        _, duty, _, _, _ = ctl.tick(phi_c, alpha_c)
        if abs(alpha_c) > p["alpha_limit"]:
            state = "FAULT"
            break
        if abs(phi_c) >= p["phi_limit"]:
            state, fell = "FALLEN", k * DT
            break
        wd = max(-1.0, min(1.0, hold + WHEEL_GAIN * (W - plant.Omega)))
        plant.step(DT, duty / top1, False, wd, False, dist.force((k + 0.5) * DT))
        phi_rec[k + 1], alpha_rec[k + 1] = plant.phi, plant.alpha
        if abs(plant.phi) >= ground:
            state, fell = "FALLEN", (k + 1) * DT
            k += 1
            break
    else:
        k = n
    m = k + 1
    return dict(t=np.arange(m) * DT, phi=phi_rec[:m], alpha=alpha_rec[:m], final_state=state,
                fall_time=fell)
