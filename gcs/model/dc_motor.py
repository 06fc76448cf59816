"""Brushed DC rotor model with the direction-dependent inertia J+/J-, (2.41)-(2.47),
Table A.2, driven by the PWM duty through the battery voltage. The twin of the SITL's
rotor model (firmware/sitl/sitl_physics.c); tests/sitl/test_physics.py checks the two
agree on shared vectors.

State per rotor x = [Omega, i] (the rotor angle mu of (2.45) is not needed), input the
voltage U.

Thesis erratum (Tables A.1 and A.2 disagree). The static speed of (2.45) with Table A.2
is Omega = G U, G = Kt / (b R + Kt Ke) = 668.2 rad/s per V, linear in the duty (U = 3.7 d),
while Table A.1's T(d) = 0.35 d + 0.26 d^2 = 4 k Omega^2 gives Omega_A1(d) =
sqrt(T(d) / 4k): at the hover duty 0.54, 1335 against 1735 rad/s (23 % low). No gain
fixes it (`static_map_fits` quotes the best linear gain's residual). Table A.2 came
from step responses (Figure 2.3), Table A.1 from static thrust measurements, so we keep
A.2 for the dynamics and A.1 for the static map with a static input correction

    U = U_bat phi(d),   phi(d) = Omega_A1(d) / (G U_nom),

which makes the steady state Table A.1's exactly at U_bat = U_nom = 3.7 V (and scales
with the battery voltage like the uncorrected model).
"""

from __future__ import annotations

import numpy as np

from gcs.model.params import DCMotor, VehicleParams, get_params


def static_gain(motor: DCMotor) -> float:
    """G = Kt / (b R + Kt Ke): the steady-state speed per volt of (2.45)."""
    return motor.Kt / (motor.b * motor.R + motor.Kt * motor.Ke)


def table_a1_speed(duty, params: "VehicleParams | str") -> np.ndarray:
    """Omega_A1(d) = sqrt(T(d) / 4k), Table A.1's rotor speed at duty d."""
    p = get_params(params)
    c1, c2 = p.duty_to_thrust
    d = np.asarray(duty, dtype=float)
    return np.sqrt(np.clip(c1 * d + c2 * d * d, 0.0, None) / (4.0 * p.k))


def voltage_of_duty(duty, params: "VehicleParams | str", battery_v: float | None = None) -> np.ndarray:
    """The corrected motor voltage U = U_bat Omega_A1(d) / (G U_nom), d clipped to [0, 1]
    (see the module docstring)."""
    p = get_params(params)
    m = p.motor
    u_bat = m.U_max if battery_v is None else battery_v
    d = np.clip(np.asarray(duty, dtype=float), 0.0, 1.0)
    return u_bat * table_a1_speed(d, p) / (static_gain(m) * m.U_max)


def effective_inertia(speed: float, net_torque: float, motor: DCMotor) -> float:
    """J of (2.44): J+ while the speed magnitude grows (sgn(Omega Omega_dot) > 0; Omega_dot
    has the sign of the net torque Kt i - b Omega for either positive J), J- while it
    falls."""
    return motor.J_plus if speed * net_torque >= 0.0 else motor.J_minus


def state_matrices(J: float, motor: DCMotor) -> tuple[np.ndarray, np.ndarray]:
    """A_r, B_r of (2.47) for a given inertia J, state [mu, Omega, i]."""
    A = np.array(
        [
            [0.0, 1.0, 0.0],
            [0.0, -motor.b / J, motor.Kt / J],
            [0.0, -motor.Ke / motor.L, -motor.R / motor.L],
        ]
    )
    B = np.array([0.0, 0.0, 1.0 / motor.L])
    return A, B


def rotor_derivative(speed: float, current: float, voltage: float, motor: DCMotor) -> np.ndarray:
    """(Omega_dot, i_dot) of (2.44)-(2.45); the rotor does not turn backwards."""
    torque = motor.Kt * current - motor.b * speed
    J = effective_inertia(speed, torque, motor)
    w_dot = torque / J
    if speed <= 0.0 and w_dot < 0.0:
        w_dot = 0.0
    i_dot = (-motor.R * current + voltage - motor.Ke * speed) / motor.L
    return np.array([w_dot, i_dot])


def derivative(x: np.ndarray, voltage: float, motor: DCMotor) -> np.ndarray:
    """x_dot of (2.45) for the state [mu, Omega, i]."""
    _, speed, current = x
    w_dot, i_dot = rotor_derivative(speed, current, voltage, motor)
    return np.array([speed, w_dot, i_dot])


def steady_state_speed(duty: float, motor: DCMotor) -> float:
    """Omega at rest of (2.45) with the uncorrected voltage U = d U_max (Table A.2 as
    printed): linear in d."""
    return static_gain(motor) * duty * motor.U_max


def poles(motor: DCMotor) -> dict[str, np.ndarray]:
    """Eigenvalues of the (Omega, i) block of (2.47) with J+ (spin-up) and J- (spin-down)."""
    return {name: np.linalg.eigvals(state_matrices(J, motor)[0][1:, 1:])
            for name, J in (("spin_up", motor.J_plus), ("spin_down", motor.J_minus))}


def simulate(duty: np.ndarray, dt: float, params: "VehicleParams | str", x0=(0.0, 0.0),
             battery_v: float | None = None, substeps: int = 1) -> np.ndarray:
    """RK4 (as the SITL, duty held over each step) of one rotor; returns (N + 1, 2)
    [Omega, i] for the duty sequence (N,)."""
    p = get_params(params)
    m = p.motor
    x = np.array(x0, dtype=float)
    out = [x.copy()]
    h = dt / substeps
    for d in np.asarray(duty, dtype=float):
        U = float(voltage_of_duty(d, p, battery_v))
        f = lambda s: rotor_derivative(s[0], s[1], U, m)  # noqa: E731
        for _ in range(substeps):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
            x[0] = max(x[0], 0.0)
        out.append(x.copy())
    return np.array(out)


def static_map_fits(params: "VehicleParams | str" = "crazyflie2", d_lo: float = 0.2) -> dict:
    """The Table A.1 / A.2 reconciliation numbers: the printed A.2 static map against
    A.1 (at hover and over d in [d_lo, 1]), the best single linear gain (least squares
    in Omega), and the corrected model (zero by construction; simulated settling checks
    it)."""
    p = get_params(params)
    m = p.motor
    d = np.linspace(d_lo, 1.0, 81)
    target = table_a1_speed(d, p)
    printed = static_gain(m) * m.U_max * d
    g_best = float(np.dot(d, target) / np.dot(d, d))
    c1, c2 = p.duty_to_thrust
    d_hover = float((-c1 + np.sqrt(c1 * c1 + 4 * c2 * p.weight)) / (2 * c2))
    rel = lambda a: (a - target) / target  # noqa: E731
    return {
        "G_rad_s_per_V": static_gain(m),
        "hover_duty": d_hover,
        "hover_speed_table_A1": float(table_a1_speed(d_hover, p)),
        "hover_speed_table_A2": steady_state_speed(d_hover, m),
        "printed_rel_error_range": (float(rel(printed).min()), float(rel(printed).max())),
        "best_linear_gain_rad_s": g_best,
        "best_linear_rel_error_range": (float(rel(g_best * d).min()), float(rel(g_best * d).max())),
    }
