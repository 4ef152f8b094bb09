"""Brushed DC motors behind an LMD18201 H-bridge, averaged over the PWM period.

The winding inductance is neglected (electrical time constant under the 1 ms control
tick), so the current is algebraic in the duty, the bridge state and the speed.

LMD18201 truth table (data sheet SNVS092, Table 1), with the PWM pin carrying the duty cycle
(tests/gyrocart/hil/test_bridge_model.py checks the winding law against it row by row):
    BRAKE PWM DIR   switches on
      0    1   1    source 1, sink 2       drive +V_s
      0    1   0    sink 1, source 2       drive -V_s
      0    0   x    source 1, source 2     terminals shorted
      1    1   1    source 1, source 2     terminals shorted (brake)
      1    1   0    sink 1, sink 2         terminals shorted (brake)
      1    0   x    none                   coast (current only through the body diodes)
So with sign-magnitude PWM (sign = DIR, |duty| on PWM) the average terminal voltage is
duty*V_s and the current always flows through two switches: R_total = R + 2 R_ds(on).
With BRAKE set, |duty| is the fraction of the period spent shorted, the rest coasting.

Public functions (the tuner converts SI gains to duty with them):
    winding_current, output_torque, motor_damping (C_m), reflected_inertia,
    duty_for_torque, torque_limits.
Speeds and torques are at the output shaft (after the gear ratio N) unless noted.
"""

import math


def total_resistance(motor, bridge):
    """Winding plus the two conducting switches (ohm)."""
    return motor.R + 2.0 * bridge.R_ds_on


def winding_current(duty, brake, emf, motor, bridge):
    """Average winding current (A, positive drives forward) for a signed duty in [-1, 1].

    emf is the back-EMF K_e * omega_motor (V).  Coasting conducts only when |emf| exceeds
    V_s plus two diode drops (energy returned to the supply through the body diodes).
    """
    Rt = motor.R + 2.0 * bridge.R_ds_on
    if not brake:
        return (duty * bridge.V_s - emf) / Rt
    d = abs(duty)
    short = -emf / Rt
    excess = abs(emf) - bridge.V_s - 2.0 * bridge.V_diode
    coast = 0.0 if excess <= 0.0 else -math.copysign(excess / motor.R, emf)
    return d * short + (1.0 - d) * coast


def output_torque(duty, brake, omega, motor, bridge):
    """(torque at the output shaft in N m, winding current in A) at output speed omega (rad/s).

    torque = N*(K_t*i - b_m*w_m - tau_c*tanh(w_m/omega_c)), w_m = N*omega; the Coulomb
    friction is smoothed over omega_c so fixed-step integration stays well behaved.
    """
    N = motor.N
    wm = N * omega
    i = winding_current(duty, brake, motor.K_e * wm, motor, bridge)
    return N * (motor.K_t * i - motor.b_m * wm - motor.tau_c * math.tanh(wm / motor.omega_c)), i


def motor_damping(motor, bridge):
    """C_m = N^2 (K_t K_e / R_total + b_m): damping the driven motor adds by itself (N m s/rad).

    It is part of the paper's C_alpha: the firmware supplies only C_alpha - C_m.
    """
    return motor.N ** 2 * (motor.K_t * motor.K_e / total_resistance(motor, bridge) + motor.b_m)


def reflected_inertia(motor):
    """N^2 J_m (kg m^2), added to k5 for the gimbal motor."""
    return motor.N ** 2 * motor.J_m


def duty_for_torque(M, omega, motor, bridge, coulomb=False):
    """Signed duty (clipped to [-1, 1]) that makes the output torque M at output speed omega.

    Inverse of output_torque in drive mode: V = R_t (M/N + b_m w_m [+ tau_c tanh]) / K_t + K_e w_m.
    """
    N = motor.N
    wm = N * omega
    tm = M / N + motor.b_m * wm
    if coulomb:
        tm += motor.tau_c * math.tanh(wm / motor.omega_c)
    V = total_resistance(motor, bridge) * tm / motor.K_t + motor.K_e * wm
    return max(-1.0, min(1.0, V / bridge.V_s))


def torque_limits(omega, motor, bridge):
    """(lowest, highest) output torque available at output speed omega (duty -1 and +1)."""
    return (output_torque(-1.0, False, omega, motor, bridge)[0],
            output_torque(1.0, False, omega, motor, bridge)[0])
