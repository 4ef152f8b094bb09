"""The compiled plant step (hil/plant, gyrocart.model.cplant) against the Python reference
gyrocart.model.plant.Plant, on seeded random carts, states and inputs.

- plant_eom.c is what gyrocart.model.codegen prints now (not stale);
- the hand-written pieces (winding current, output torque, the step's torque law, encoder
  count) give Python's doubles exactly: they are transcribed operation for operation;
- the generated equations of motion, solved, match dynamics.make_accel to 1e-12 relative
  (sympy's expressions are ordered otherwise than the hand-written closed form: the same
  values, not the same roundings);
- the RK4 step is Plant.step's: Plant with its accelerations taken from the C model steps
  bit for bit as the C step does, interpolation and edges included;
- so the whole C step matches Plant.step to 1e-12 relative per step, and a closed-loop
  run (closedloop.run, the paper's law through the motors) to 1e-9 over 3 s.
"""

import ctypes
import math
import pathlib
import random

import pytest

from cartdocs import random_cart
from repo_paths import ROOT, make

from gyrocart.model import closedloop, motor
from gyrocart.model.cart import load_cart
from gyrocart.model.dynamics import make_accel
from gyrocart.model.plant import Plant
from gyrocart.model.sensors import count

STATE = ("phi", "alpha", "phidot", "alphadot", "Omega", "theta", "tilt")
OUTPUTS = ("i_gimbal", "i_wheel", "M_u", "M_w")
EOM = pathlib.Path("hil/plant/plant_eom.c")


@pytest.fixture(scope="module")
def cp():
    lib, = make("hil/build/libgyrocart-plant.so")
    from gyrocart.model import cplant
    cplant.library(str(lib))
    return cplant


def carts(n=16):
    for seed in range(n):
        conf = "double" if seed % 2 else "single"
        yield random_cart(seed, configuration=conf, load=seed % 3 != 0, curve=seed % 4 != 0)


def random_state(rng):
    return dict(phi=rng.uniform(-1.0, 1.0), alpha=rng.uniform(-1.4, 1.4), phidot=rng.uniform(-3, 3),
                alphadot=rng.uniform(-8, 8), Omega=rng.uniform(-700, 700))


def random_inputs(rng):
    # duties beyond [-1, 1] (clipped), exactly +-1, BRAKE in every combination
    def duty():
        return rng.choice([rng.uniform(-1.3, 1.3), rng.uniform(-1, 1), 1.0, -1.0, 0.0])
    return (1e-3, duty(), rng.random() < 0.4, duty(), rng.random() < 0.4, rng.uniform(-5, 5))


def rel(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


def test_generated_eom_is_current():
    from gyrocart.model.codegen import source
    assert (ROOT / EOM).read_text() == source(), \
        "%s is stale: `make plant-eom` regenerates it from gyrocart/model/symbolic.py" % EOM


def test_motor_pieces_are_pythons(cp):
    lib = cp.library()
    rng = random.Random(11)
    for cart in carts():
        br = cp.bridge_of(cart.bridge)
        for m in (cart.gimbal_motor, cart.wheel_motor):
            cm = cp.motor_of(m)
            for _ in range(300):
                duty = rng.choice([rng.uniform(-1, 1), 1.0, -1.0, 0.0])
                brake = rng.random() < 0.5
                # speeds up to past the coasting threshold (emf above V_s + 2 V_diode)
                omega = rng.uniform(-1, 1) * 3 * cart.bridge.V_s / (m.K_e * m.N)
                emf = m.K_e * m.N * omega
                assert lib.plant_winding_current(duty, brake, emf, cm, br) == \
                    motor.winding_current(duty, brake, emf, m, cart.bridge)
                i = ctypes.c_double()
                assert (lib.plant_output_torque(duty, brake, omega, cm, br, ctypes.byref(i)), i.value) == \
                    motor.output_torque(duty, brake, omega, m, cart.bridge)


def test_step_torque_is_plants(cp):
    """The torque inside Plant.step: its _torque_law and Coulomb term, as f adds them."""
    lib = cp.library()
    rng = random.Random(12)
    for cart in carts():
        p = Plant(cart)
        br = cp.bridge_of(cart.bridge)
        gm, wm = cart.gimbal_motor, cart.wheel_motor
        nw = 2.0 if cart.double else 1.0
        for m, n, ratio, tc, wc, ke in ((gm, 1.0, gm.N, gm.tau_c * gm.N, gm.omega_c / gm.N, gm.K_e * gm.N),
                                        (wm, nw, 1.0, wm.tau_c * nw, wm.omega_c, wm.K_e)):
            cm = cp.motor_of(m)
            for _ in range(300):
                duty = rng.choice([rng.uniform(-1.3, 1.3), 1.0, -1.0, 0.0])
                brake = rng.random() < 0.5
                speed = rng.uniform(-1, 1) * 3 * cart.bridge.V_s / ke
                A, B, X = p._torque_law(duty, brake, m, n, ratio)
                ref = A + B * speed - tc * math.tanh(speed / wc) + (X(ke * speed) if X else 0.0)
                assert lib.plant_step_torque(duty, brake, speed, cm, n, ratio, br) == ref


def test_count_is_pythons(cp):
    lib = cp.library()
    rng = random.Random(13)
    for _ in range(5000):
        cpr = rng.choice([400, 1024, 2000, 4096, 7])
        off = rng.uniform(-0.1, 0.1)
        # angles on and next to count boundaries as well as anywhere
        a = rng.choice([rng.uniform(-50, 50), rng.randint(-3000, 3000) * 2 * math.pi / cpr - off])
        assert lib.plant_count(a, cpr, off) == count(a, cpr, off)


def test_generated_accelerations_match_dynamics(cp):
    lib = cp.library()
    rng = random.Random(14)
    out = (ctypes.c_double * 3)()
    worst = 0.0
    for cart in carts():
        acc = make_accel(cart, dynamic_omega=True)
        par = cp.params_of(cart)
        for _ in range(100):
            x = random_state(rng)
            Mu, Fd, Mw = rng.uniform(-1, 1), rng.uniform(-5, 5), rng.uniform(-0.3, 0.3)
            ref = acc(x["phi"], x["alpha"], x["phidot"], x["alphadot"], x["Omega"], Mu, Fd, Mw)
            lib.plant_accel(par, x["phi"], x["alpha"], x["phidot"], x["alphadot"], x["Omega"], Mu, Fd, Mw, out)
            for r, g in zip(ref, out):
                worst = max(worst, rel(r, g))
    assert worst <= 1e-12, worst


def c_accel(cp, par):
    """dynamics.make_accel's accel computed by the C model (plant_accel)."""
    lib = cp.library()
    out = (ctypes.c_double * 3)()

    def accel(phi, alpha, phid, alphad, Om, Mu, Fd, Mw):
        lib.plant_accel(par, phi, alpha, phid, alphad, Om, Mu, Fd, Mw, out)
        return out[0], out[1], out[2]
    return accel


def test_rk4_step_is_plants(cp):
    """Plant.step with the C accelerations = the C step, to the last bit: the integrator,
    the torque laws, the tilt filter, the outputs, interpolation and edges are Python's."""
    rng = random.Random(15)
    for k, cart in enumerate(carts()):
        substeps = 1 + k % 3
        for _ in range(20):
            x = random_state(rng)
            ref = Plant(cart, substeps=substeps, **x)
            got = cp.CPlant(cart, substeps=substeps, **x)
            ref._accel = c_accel(cp, got.params)
            for _ in range(5):
                args = random_inputs(rng)
                ref.step(*args)
                got.step(*args)
                for n in STATE + OUTPUTS + ("t", "overcurrent"):
                    assert getattr(got, n) == getattr(ref, n), (n, getattr(got, n), getattr(ref, n))
                assert got.counts() == ref.counts()
                u = rng.random()
                assert got.interpolate(u) == ref.interpolate(u)
                for ch in ("tilt", "gimbal", "tach"):
                    assert got.edges(ch) == ref.edges(ch), ch


def test_edges_many_per_step(cp):
    """A fast wheel crosses more tach counts in a step than CPlant's first buffer holds."""
    cart = load_cart()
    cart = cart.with_(tach_cpr=10 * cart.tach_cpr)
    ref, got = Plant(cart), cp.CPlant(cart)
    ref._accel = c_accel(cp, got.params)
    for p in (ref, got):
        p.step(1e-3, 0.0, False, 1.0, False)
    e = got.edges("tach")
    assert len(e) > 64 and e == ref.edges("tach")


def test_step_matches_plant(cp):
    rng = random.Random(16)
    worst = 0.0
    for cart in carts():
        for _ in range(40):
            x = random_state(rng)
            ref, got = Plant(cart, **x), cp.CPlant(cart, **x)
            for _ in range(3):
                args = random_inputs(rng)
                ref.step(*args)
                got.step(*args)
                for n in STATE + OUTPUTS:
                    worst = max(worst, rel(getattr(ref, n), getattr(got, n)))
    assert worst <= 1e-12, worst


def test_closed_loop_trajectory_matches_plant(cp, monkeypatch):
    """closedloop.run (the paper's law through the motors, 1 ms hold, the wheel's speed loop)
    for 3 s on Plant and on the C step: every sample within 1e-9 of the state's range.
    (With the true state fed back: quantized counts would turn a 1e-13 difference at a
    count boundary into a whole count.)"""
    cart = load_cart()
    gains = (-0.2, 0.1, 2.67)          # test_plant.py's stable three-gain law for this cart
    x0 = (math.radians(2), math.radians(25), 0.0, 0.0)
    ref = closedloop.run(cart, gains, x0, 3.0)
    monkeypatch.setattr(closedloop, "Plant", cp.CPlant)
    got = closedloop.run(cart, gains, x0, 3.0)
    assert ref["fell"] is None and got["fell"] is None
    X, Y = ref["X"], got["X"]
    for j in range(X.shape[1]):
        scale = abs(X[:, j]).max()
        err = abs(X[:, j] - Y[:, j]).max() / scale
        assert err <= 1e-9, (j, err)
    # and the run is not trivial: the gimbal swung
    assert abs(X[:, 1]).max() > math.radians(20)
