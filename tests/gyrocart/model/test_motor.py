import pytest

from gyrocart.model.cart import load_cart
from gyrocart.model.motor import (duty_for_torque, motor_damping, output_torque, reflected_inertia,
                                  total_resistance, winding_current)


@pytest.fixture(scope="module")
def cart():
    return load_cart()


def test_bridge_states(cart):
    m, b = cart.gimbal_motor, cart.bridge
    Rt = total_resistance(m, b)
    assert Rt == pytest.approx(m.R + 0.66)
    assert winding_current(1.0, False, 0.0, m, b) == pytest.approx(b.V_s / Rt)       # stall, full drive
    assert winding_current(-0.5, False, 2.0, m, b) == pytest.approx((-0.5 * b.V_s - 2.0) / Rt)
    assert winding_current(0.0, False, 2.0, m, b) == pytest.approx(-2.0 / Rt)        # PWM low: shorted
    assert winding_current(1.0, True, 2.0, m, b) == pytest.approx(-2.0 / Rt)         # brake
    assert winding_current(0.0, True, 2.0, m, b) == 0.0                              # coast
    e = b.V_s + 2 * b.V_diode + 1.0                                                  # above the supply
    assert winding_current(0.0, True, e, m, b) == pytest.approx(-1.0 / m.R)
    assert winding_current(0.5, True, 2.0, m, b) == pytest.approx(0.5 * -2.0 / Rt)   # half brake, half coast


def test_damping_and_inversion(cart):
    m, b = cart.gimbal_motor, cart.bridge
    # C_m is minus the slope of torque against speed at fixed duty (away from Coulomb friction)
    w, h = 5.0, 1e-4
    slope = (output_torque(0.3, False, w + h, m, b)[0] - output_torque(0.3, False, w - h, m, b)[0]) / (2 * h)
    tanh_slope = m.N * m.tau_c * m.N / m.omega_c * (1 - __import__("math").tanh(m.N * w / m.omega_c) ** 2)
    assert -slope - tanh_slope == pytest.approx(motor_damping(m, b), rel=1e-6)
    assert reflected_inertia(m) == pytest.approx(m.N ** 2 * m.J_m)
    for M, w in ((0.1, 2.0), (-0.2, -1.0), (0.05, 0.0)):
        d = duty_for_torque(M, w, m, b, coulomb=True)
        assert -1 < d < 1
        assert output_torque(d, False, w, m, b)[0] == pytest.approx(M, rel=1e-9, abs=1e-12)
    assert duty_for_torque(100.0, 0.0, m, b) == 1.0


def test_torque_available_falls_with_speed(cart):
    m, b = cart.gimbal_motor, cart.bridge
    t0 = output_torque(1.0, False, 0.0, m, b)[0]
    t1 = output_torque(1.0, False, 10.0, m, b)[0]
    assert t0 > t1 > 0
