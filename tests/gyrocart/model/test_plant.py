import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gyrocart.model.cart import load_cart
from gyrocart.model.dynamics import make_accel
from gyrocart.model.motor import duty_for_torque, motor_damping, output_torque
from gyrocart.model.plant import Plant
from gyrocart.model.sensors import count


@pytest.fixture(scope="module")
def cart():
    return load_cart()


def _reference(cart, x0, T, gd, wd, Fd=0.0):
    """The same plant through scipy's adaptive integrator and the public motor functions."""
    acc = make_accel(cart, dynamic_omega=True)
    wc = 2 * math.pi * cart.tilt_bandwidth_hz
    nw = 2 if cart.double else 1

    def f(t, x):
        phi, alpha, phid, alphad, Om, th, ti = x
        Mu = output_torque(gd, False, alphad, cart.gimbal_motor, cart.bridge)[0]
        Mw = nw * output_torque(wd, False, Om, cart.wheel_motor, cart.bridge)[0]
        a, b, o = acc(phi, alpha, phid, alphad, Om, Mu, Fd, Mw)
        return [phid, alphad, a, b, o, Om, wc * (phi - ti)]
    sol = solve_ivp(f, (0, T), x0, rtol=1e-11, atol=1e-12, method="DOP853")
    return sol.y[:, -1]


@pytest.mark.parametrize("conf", ["single", "double"])
def test_step_matches_adaptive_reference(cart, conf):
    c = cart.with_(configuration=conf)
    x0 = [0.02, 0.3, 0.1, -0.5, c.Omega, 0.0, 0.02]
    ref = _reference(c, x0, 0.3, 0.05, 0.95, Fd=0.2)
    errs = []
    for n in (1, 2):
        p = Plant(c, *x0[:4], Omega=x0[4], substeps=n)
        for _ in range(300):
            p.step(1e-3, 0.05, False, 0.95, False, F_d=0.2)
        assert p.t == pytest.approx(0.3)
        got = np.array([p.phi, p.alpha, p.phidot, p.alphadot, p.Omega, p.theta, p.tilt])
        errs.append(np.abs(got - ref))
    e1, e2 = errs
    # one RK4 step per ms: angles within 2 urad, rates within 20 urad/s, after 300 steps
    assert np.all(e1[[0, 1, 5, 6]] < 2e-6) and np.all(e1[[2, 3, 4]] < 2e-5)
    # and it converges at (better than) fourth order
    assert np.all(e2[:5] < e1[:5] / 16)


@pytest.mark.parametrize("coulomb", [False, True])
def test_closed_loop_through_the_motor(cart, coulomb):
    """The paper's law as a duty command at 1 ms, minus the motor's own damping C_m, keeps the
    cart up.  Without Coulomb friction it settles; with it the gimbal's friction (N tau_c, about
    K_alpha x 6 deg here) leaves a bounded limit cycle, as stiction does in a real gimbal."""
    import dataclasses
    if not coulomb:
        cart = dataclasses.replace(cart, gimbal_motor=dataclasses.replace(cart.gimbal_motor, tau_c=0.0)).derive()
    gm, br = cart.gimbal_motor, cart.bridge
    Ka, Ca, Kp = -0.2, 0.1, 2.67
    Cm = motor_damping(gm, br)
    Rt = gm.R + 2 * br.R_ds_on
    p = Plant(cart, phi=math.radians(2), alpha=math.radians(25))
    wm = cart.wheel_motor
    hold = duty_for_torque(wm.b_m * cart.Omega + wm.tau_c, cart.Omega, wm, br)   # keeps the wheel at speed
    peak = 0.0
    for i in range(6000):
        # docs/model.md, the gimbal motor: V = (R_t/(N K_t)) (-K_alpha alpha - (C_alpha - C_m) alphadot + K_phi phi)
        V = Rt / (gm.N * gm.K_t) * (-Ka * p.alpha - (Ca - Cm) * p.alphadot + Kp * p.phi)
        p.step(1e-3, max(-1.0, min(1.0, V / br.V_s)), False, hold, False)
        assert abs(p.phi) < math.radians(6)
        if i > 2000:
            peak = max(peak, abs(p.phi), abs(p.alpha) / 5)
    if coulomb:
        assert math.radians(0.2) < peak < math.radians(2.5)
    else:
        assert peak < math.radians(0.01)
    assert p.Omega == pytest.approx(cart.Omega, rel=0.02)


def test_spin_up_and_reaction(cart):
    p = Plant(cart, Omega=0.0)
    p.step(1e-3, 0.0, False, 1.0, False)
    Rt = cart.wheel_motor.R + 2 * cart.bridge.R_ds_on
    assert p.i_wheel == pytest.approx(cart.bridge.V_s / Rt)
    last = 0.0
    for i in range(12000):
        p.step(1e-3, 0.0, False, 1.0, False)
        assert p.Omega > last
        last = p.Omega
    assert p.Omega * 60 / (2 * math.pi) > 5000
    # reaction: with the cage tilted, spinning the wheel up rolls the cart the other way
    a = 0.3
    q = Plant(cart, alpha=a, Omega=0.0)
    q.step(1e-4, 0.0, False, 1.0, False)
    k = cart.k
    M11 = k["k9"] + math.cos(a) ** 2 * k["k4"] + math.sin(a) ** 2 * (k["k6"] - cart.I_G33)
    phidd = -math.sin(a) * q.M_w / M11
    assert q.phi == pytest.approx(0.5 * phidd * 1e-8, rel=1e-2)
    assert q.phi < 0


def test_brake_and_coast(cart):
    def run(duty, brake):
        p = Plant(cart, alphadot=5.0, Omega=0.0)
        for _ in range(20):
            p.step(1e-3, duty, brake, 0.0, True)
        return p.alphadot
    assert run(1.0, True) < run(0.0, True) < 5.0            # braking stops it faster than coasting
    assert run(1.0, True) == pytest.approx(run(0.0, False), rel=1e-9)   # brake = PWM low (shorted)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_sensors_and_edges(cart, direction):
    p = Plant(cart, phi=math.radians(1.0), alphadot=3.0 * direction, Omega=direction * cart.Omega)
    assert p.counts()[0] == 20                                # 20 counts per degree
    cpr = cart.gimbal_cpr
    n_edges = 0
    for _ in range(5):
        p.step(1e-3, 0.0, False, 0.9 * direction, False)
        e = p.edges("gimbal")
        n0, n1 = count(p.p0[1], cpr), count(p.p1[1], cpr)
        assert len(e) == abs(n1 - n0)
        fr = [s for s, _ in e]
        assert fr == sorted(fr) and all(0 <= s <= 1 for s in fr)
        for s, n in e:
            level = (n if direction > 0 else n + 1) * 2 * math.pi / cpr
            assert abs(p.interpolate(s)[1] - level) < 1e-9
            assert count(p.interpolate(min(1.0, s + 1e-5))[1], cpr) == n
        if e:
            assert e[-1][1] == n1
        n_edges += len(e)
        tach = p.edges("tach")
        assert len(tach) in (33, 34)                        # 400 counts/rev at 5000 rpm: 33.3 per ms
        assert [n for _, n in tach] == [tach[0][1] + int(direction) * i for i in range(len(tach))]
    assert n_edges > 5
    # interpolation is exact at the ends
    assert np.allclose(p.interpolate(0.0), p.p0) and np.allclose(p.interpolate(1.0), p.p1)


def test_tilt_sensor_bandwidth(cart):
    """A ramp in phi is seen 1/(2 pi 80 Hz) = 2 ms late."""
    p = Plant(cart, phidot=0.2, Omega=0.0)
    for _ in range(30):
        p.step(1e-3, 0.0, True, 0.0, True)
        p.phidot = 0.2; p.alphadot = 0.0; p.alpha = 0.0   # hold the ramp
    lag = (p.phi - p.tilt) / 0.2
    assert lag == pytest.approx(1 / (2 * math.pi * 80), rel=0.02)


def test_closedloop_module_with_sensors(cart):
    from gyrocart.model.closedloop import run
    r = run(cart, (-0.2, 0.1, 2.67), [math.radians(2), math.radians(25), 0.0, 0.0], 3.0, sensors=True)
    X = r["X"]
    assert r["fell"] is None and np.all(np.isfinite(X))
    assert np.max(np.abs(X[1500:, 0])) < math.radians(2.5)          # the friction limit cycle, bounded
    assert np.nanmax(np.abs(r["duty_gimbal"])) < 1.0
    assert abs(X[-1, 4] - cart.Omega) < 0.01 * cart.Omega             # the wheel loop holds the speed
    r = run(cart, (0.2, 0.1, 2.67), [math.radians(2), math.radians(25), 0.0, 0.0], 3.0)
    assert r["fell"] is not None                                       # K_alpha > 0 falls here too
