"""Recordings of the body experiment made from the model, with a known truth: the Plant
balancing under a law like the firmware's (u = -K_alpha alpha - C_alpha alpha' + K_phi phi
+ M_2, the motor's own back-EMF damping taken off C_alpha as the firmware's gains are, in
duty steps, rates from count differences through a first-order filter, the duty applied one
tick late), the flywheel held near its speed by a proportional loop like the firmware's
(every 16 ticks, on the speed measured from the tachometer's count over 64 ticks: its
duty jumps with that measurement's resolution), the encoders quantized (Plant's count model, with
the cart's offsets) and white noise added before quantization.  The gains are the LQR
design on the truth (a person balancing a cart has gains that balance it)."""

import math

import numpy as np

from gyrocart.identify import plan
from gyrocart.model import design
from gyrocart.model.plant import Plant
from gyrocart.model.sensors import count

PRE = 15             # ticks recorded before each step of m2
RATE_HZ = 40.0       # the law's rate filter corner (the firmware's rate_cutoff)


def body_segments(truth, noise_counts=0.0, seed=0, steps=plan.BODY_STEPS, records=plan.BODY_RECORDS,
                  wheel_rpm=None):
    rng = np.random.default_rng(seed)
    gains = design.lqr(truth)["gains"]
    gm, br = truth.gimbal_motor, truth.bridge
    Rt = gm.R + 2 * br.R_ds_on
    per_duty = gm.N * gm.K_t * br.V_s / Rt                  # N m per unit duty at stall
    C_m = gm.N ** 2 * gm.K_t * gm.K_e / Rt
    Om_set = truth.Omega if wheel_rpm is None else wheel_rpm * 2 * math.pi / 60
    p = Plant(truth, phi=0.002, Omega=Om_set)
    ts, gs = 2 * math.pi / truth.tilt_cpr, 2 * math.pi / truth.gimbal_cpr
    epr = truth.tach_cpr // 4
    wm = truth.wheel_motor
    Rw = wm.R + 2 * br.R_ds_on
    hold = (wm.K_e * Om_set + Rw * (wm.b_m * Om_set + wm.tau_c) / wm.K_t) / br.V_s
    hold_steps = int(round(hold * 800 - 1))
    rpm_per_count = 60.0 / (epr * 0.064)
    set_rpm = Om_set * 60 / (2 * math.pi)
    counts = []
    a_f = 1.0 - math.exp(-2 * math.pi * RATE_HZ * 1e-3)
    state = dict(last=0.0, rate=0.0, prev=None, wd=hold_steps, wlast=hold_steps, k=0)

    def tick(m2):
        """One control tick; returns the record (phi, alpha, duty steps, wheel count)."""
        c_phi = count(p.tilt + rng.normal(0.0, noise_counts) * ts, truth.tilt_cpr, truth.tilt_offset)
        c_al = count(p.alpha + rng.normal(0.0, noise_counts) * gs, truth.gimbal_cpr, truth.gimbal_offset)
        c_w = count(p.theta, epr)
        phi, al = c_phi * ts, c_al * gs
        if state["prev"] is not None:
            state["rate"] += a_f * ((al - state["prev"]) / 1e-3 - state["rate"])
        state["prev"] = al
        M = -gains["K_alpha"] * al - (gains["C_alpha"] - C_m) * state["rate"] + gains["K_phi"] * phi
        steps_ = int(round(M / per_duty * 800 - math.copysign(1.0, M))) if M else 0
        steps_ = max(-600, min(600, steps_ + m2))
        counts.append(c_w)
        if state["k"] % 16 == 0 and len(counts) > 64:
            rpm = (counts[-1] - counts[-65]) * rpm_per_count
            state["wd"] = int(min(799, max(1, hold_steps + 10 * (set_rpm - rpm))))
        state["k"] += 1
        gd = state["last"]
        p.step(1e-3, gd, False, (state["wlast"] + 1) / 800.0, False)
        state["last"] = float(np.sign(steps_) * (abs(steps_) + 1) / 800.0) if steps_ else 0.0
        state["wlast"] = state["wd"]
        return c_phi, c_al, steps_, state["wd"], c_w

    for _ in range(1000):                          # settle
        tick(0)
    segs = []
    for m2 in steps:
        rows, states = [], []
        before = segs[-1]["m2"] if segs else 0
        for k in range(records):
            states.append((p.phi, p.phidot, p.alpha, p.alphadot, p.Omega, p.tilt))
            rows.append(tick(before if k < PRE else m2))
        a = np.array(rows)
        segs.append(dict(phi=a[:, 0], alpha=a[:, 1], gimbal_duty=a[:, 2], wheel_duty=a[:, 3],
                         wheel_count=a[:, 4], m2=m2,
                         states=np.array(states)))
        for _ in range(plan.BODY_REST_MS):
            tick(m2)
    return segs
