"""Brushed DC rotor model with the direction-dependent inertia J+/J-, (2.41)-(2.47),
Table A.2. State x = [mu, mu_dot, i] (rotor angle, speed, armature current), input the
voltage U = d * U_max."""

from __future__ import annotations

import numpy as np

from gcs.model.params import DCMotor


def effective_inertia(speed: float, accel_sign_source: float, motor: DCMotor) -> float:
    """J of (2.44): J+ while the speed magnitude grows (sgn(mu_dot mu_ddot) > 0), J-
    while it falls."""
    return motor.J_plus if speed * accel_sign_source >= 0.0 else motor.J_minus


def state_matrices(J: float, motor: DCMotor) -> tuple[np.ndarray, np.ndarray]:
    """A_r, B_r of (2.47) for a given inertia J."""
    A = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, -motor.b / J, motor.Kt / J],
            [0.0, -motor.Ke / motor.L, -motor.R / motor.L],
        ]
    )
    B = np.array([0.0, 0.0, 1.0 / motor.L])
    return A, B


def derivative(x: np.ndarray, voltage: float, motor: DCMotor) -> np.ndarray:
    """x_dot of (2.45). The sign of mu_ddot that selects J is the sign of the net torque
    Kt i - b mu_dot, which has the sign of mu_ddot for either positive J."""
    _, speed, current = x
    torque = motor.Kt * current - motor.b * speed
    J = effective_inertia(speed, torque, motor)
    A, B = state_matrices(J, motor)
    return A @ x + B * voltage


def steady_state_speed(duty: float, motor: DCMotor) -> float:
    """Omega at rest of (2.45): 0 = -b W + Kt i, 0 = -R i + U - Ke W."""
    U = duty * motor.U_max
    return motor.Kt * U / (motor.b * motor.R + motor.Kt * motor.Ke)
