"""Recordings made from the model itself, with a known truth: what the firmware's capture
would hold if the cart were the model.  Made with the project's Plant and its encoder
model (Plant.counts: the cart file's offset, floor quantization), not with the fitting
code's own simulation, and with the duty decided at tick k driving the plant from the
step after it (the firmware's one tick of delay, gimbal.DELAY)."""

import math

import numpy as np

from gyrocart.identify import plan
from gyrocart.identify.pwm import duty_fraction
from gyrocart.model.plant import Plant
from gyrocart.model.sensors import count

PRE = 20        # ticks recorded at rest before each pulse starts


def gimbal_segments(truth, noise_counts=0.0, seed=0, pulses=None):
    """[dict(duty=[steps per tick], alpha=[counts per tick])] for the plan's pulses, one
    plant for the whole sequence (each segment starts where the last one stopped);
    noise_counts: sd of a white noise added to the angle before quantization, in counts."""
    rng = np.random.default_rng(seed)
    p = Plant(truth, Omega=0.0)
    scale = 2 * math.pi / truth.gimbal_cpr
    segs = []
    last = 0.0
    for duty, ms in (pulses or plan.gimbal_pulses()):
        d = np.r_[np.zeros(PRE), np.full(ms, duty), np.zeros(plan.SETTLE_MS)].astype(int)
        a = np.empty(d.size, dtype=int)
        for k in range(d.size):
            a[k] = count(p.alpha + rng.normal(0.0, noise_counts) * scale, truth.gimbal_cpr,
                         truth.gimbal_offset)
            p.step(1e-3, float(duty_fraction(last)), False, 0.0, False)
            last = d[k]
            p.phi = p.tilt = p.phidot = 0.0
        # the rest between recordings (braked, unrecorded)
        for _ in range(plan.REST_MS):
            p.step(1e-3, float(duty_fraction(last)), False, 0.0, False)
            last = 0
            p.phi = p.tilt = p.phidot = 0.0
        segs.append(dict(duty=d, alpha=a))
    return segs


def flywheel_recording(truth, duty=plan.WHEEL_DUTY, spin_s=plan.SPIN_S, coast_s=plan.COAST_S,
                       dec=plan.WHEEL_DECIMATE, noise_counts=0.0, seed=0, offset_counts=0, start=207):
    """dict(ticks, duty, count, ms): a spin-up from rest started `start` ticks into the
    recording, the tachometer's edge count every `dec` ticks (plus a start value
    `offset_counts`), duty per record (0: coasting)."""
    rng = np.random.default_rng(seed)
    p = Plant(truth, Omega=0.0)
    epr = truth.tach_cpr // 4       # the tach's edges per revolution, as the firmware counts them
    on = int(round(spin_s * 1000))
    n = start + int(round((spin_s + coast_s) * 1000))
    ticks, duties, counts = [], [], []
    last = 0
    for k in range(n):
        dk = duty if start <= k < start + on else 0
        if k % dec == 0:
            ticks.append(k)
            duties.append(dk)
            counts.append(offset_counts + count(p.theta + rng.normal(0.0, noise_counts) * 2 * math.pi
                                                / epr, epr))
        if last:
            p.step(1e-3, 0.0, False, float(duty_fraction(last)), False)
        else:
            p.step(1e-3, 0.0, False, 0.0, True)
        last = dk
        p.phi = p.tilt = p.phidot = 0.0
        p.alpha = p.alphadot = 0.0
    return dict(ticks=np.array(ticks), duty=np.array(duties), count=np.array(counts), ms=on)
