"""Closed-loop rotor-speed control (thesis 4.2): the set-point weighted PID of (B.1)-(B.3)
with the parameters of Table 4.1 and the MRAC with the MIT rule (4.4), (B.4)-(B.11)
with the parameters of Table 4.2, per rotor, on the DC rotor of (2.41)-(2.47) with
Table A.2. The twins of the rotor PID (firmware/src/fc_pid.c through fc_rotor_ctrl.c) and
fc_mrac.c (tests/model/test_rotor_twins.py runs both on the same inputs).

Units: the controllers map rotor speeds (rad/s) to the motor voltage U (V), the input of
(2.42); the flight core turns U into a duty cycle through the Table A.1/A.2 correction
(gcs.model.dc_motor.voltage_of_duty), so in voltage the plant is Table A.2's DC motor.

Thesis erratum (Table 4.1): u_min = 500, u_max = 4500 cannot be volts (the battery gives
3.7 V; K = 0.0015 V s/rad turns the 2500 rad/s step into 3.75 V). We saturate at what
the actuator gives: U in [0, U(d = 1)] (voltage_max(), 3.94 V at a full battery: the voltage
whose corrected steady state is Table A.1's speed at full duty).

Thesis erratum (Table 4.2, (4.4)): alpha = 1780 "such that Gm(0) matches n/d2", the
plant's static gain (ours 668 rad/s/V: n/d2 = Kt / (b R + Kt Ke)). With the MIT-rule
law u = theta_u uc - theta_y y of (B.5) and uc the reference speed (which the adaptation
rates Gamma ~ 1e-8 need: they move theta_u ~ 1/668 V s/rad within a second only with
uc ~ 1e3 rad/s), Gm(0) = alpha would make the rotor follow 1780 Omega_r. The reference
model must have unit static gain: alpha = 1 here, and the printed value is quoted.

Thesis erratum ((B.2) D part): the sign of fc_pid.c (plus, from s = (1 - z^-1) / h).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from gcs.model.dc_motor import static_gain, voltage_of_duty
from gcs.model.params import DCMotor, get_params


# The parameter set whose tables the laws default to (facts.toml [params.vehicles.*]).
_DEFAULT = get_params("crazyflie2")


def voltage_max(params="crazyflie2") -> float:
    """U(d = 1): the largest voltage the corrected PWM gives at a full battery (from the
    set's motor U_max, pwm and k; the core's fc_rotor_voltage_of_duty(p, 1))."""
    return float(voltage_of_duty(1.0, params))


@dataclass(frozen=True, kw_only=True)
class _RotorLaw:
    """What both rotor-speed laws share: the sample period (the parameter set's rotor
    control period, h = 0.002 s of Tables 4.1-4.2) and the actuator's voltage bounds
    (U in [0, U(d = 1)], voltage_max() of the default set)."""

    h: float = _DEFAULT.rotor_control_h
    u_min: float = 0.0
    u_max: float = voltage_max(_DEFAULT)


@dataclass(frozen=True)
class RotorPidGains(_RotorLaw):
    """Table 4.1 (K, Ti, Td, N, gamma, beta; the parameter set's rotor_pid) with the
    actuator's voltage bounds; printed_u_bounds quotes the thesis (see the erratum)."""

    K: float = _DEFAULT.rotor_pid["K"]
    Ti: float = _DEFAULT.rotor_pid["Ti"]
    Td: float = _DEFAULT.rotor_pid["Td"]
    N: float = _DEFAULT.rotor_pid["N"]
    gamma: float = _DEFAULT.rotor_pid["gamma"]
    beta: float = _DEFAULT.rotor_pid["beta"]
    printed_u_bounds: tuple[float, float] = (500.0, 4500.0)


@dataclass(frozen=True)
class MracParams(_RotorLaw):
    """Table 4.2 (Gamma_u, Gamma_y, omega_m, xi_m; the parameter set's rotor_mrac) with
    alpha = 1 (see the erratum; printed_alpha quotes the thesis)."""

    gamma_u: float = _DEFAULT.rotor_mrac["gamma_u"]
    gamma_y: float = _DEFAULT.rotor_mrac["gamma_y"]
    omega_m: float = _DEFAULT.rotor_mrac["omega_m"]
    xi_m: float = _DEFAULT.rotor_mrac["xi_m"]
    alpha: float = _DEFAULT.rotor_mrac["alpha"]
    printed_alpha: float = 1780.0


class RotorPid:
    """(B.1)-(B.3): P = K (beta r - y), I += K h / Ti (r - y) while unsaturated,
    D = Td/(Td + N h) D + K Td N/(Td + N h) [gamma (r - r_prev) - (y - y_prev)]."""

    def __init__(self, g: RotorPidGains):
        self.g = g
        self.reset()

    def reset(self, i0: float = 0.0):
        self.i, self.d, self.prev = i0, 0.0, None

    def update(self, r: float, y: float) -> float:
        g = self.g
        r_prev, y_prev = self.prev if self.prev is not None else (r, y)
        p = g.K * (g.beta * r - y)
        den = g.Td + g.N * g.h
        self.d = g.Td / den * self.d + g.K * g.Td * g.N / den * (g.gamma * (r - r_prev) - (y - y_prev))
        u = p + self.i + self.d
        us = min(max(u, g.u_min), g.u_max)
        if us == u:
            self.i += g.K * g.h / g.Ti * (r - y)
        self.prev = (r, y)
        return us


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Phi = e^{Ah}, Gamma = int_0^h e^{As} ds B (the augmented exponential of (2.59))."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B
    E = expm(M * h)
    return E[:n, :n], E[:n, n]


class RotorMrac:
    """MIT-rule MRAC, (B.5), (B.11): u = theta_u uc - theta_y y,
        theta_u' = -Gamma_u e F uc,  theta_y' = Gamma_y e F y,  e = y - ym,
    ym = Gm uc with Gm = alpha wm^2 / (s^2 + 2 xi wm s + wm^2) (4.4), the sensitivity
    filter F = A'm / Am = (2 xi wm s + wm^2) / Am (B.10); the three second-order systems
    discretised by ZOH, the gains by forward differences (B.2 text)."""

    def __init__(self, m: MracParams):
        self.m = m
        w, z = m.omega_m, m.xi_m
        A = np.array([[0.0, 1.0], [-w * w, -2 * z * w]])
        self.phi, self.gam = zoh(A, np.array([0.0, 1.0]), m.h)
        self.c_model = np.array([m.alpha * w * w, 0.0])  # ym = c . x
        self.c_filter = np.array([w * w, 2 * z * w])  # F = (wm^2 + 2 xi wm s) / Am
        self.reset()

    def reset(self, theta_u: float = 0.0, theta_y: float = 0.0):
        self.xm = np.zeros(2)
        self.xu = np.zeros(2)
        self.xy = np.zeros(2)
        self.theta_u, self.theta_y = theta_u, theta_y

    def update(self, r: float, y: float) -> float:
        m = self.m
        e = y - float(self.c_model @ self.xm)
        fu, fy = float(self.c_filter @ self.xu), float(self.c_filter @ self.xy)
        u = self.theta_u * r - self.theta_y * y
        self.theta_u += -m.h * m.gamma_u * e * fu
        self.theta_y += m.h * m.gamma_y * e * fy
        self.xm = self.phi @ self.xm + self.gam * r
        self.xu = self.phi @ self.xu + self.gam * r
        self.xy = self.phi @ self.xy + self.gam * y
        return min(max(u, m.u_min), m.u_max)


def dc_rotor_step(motor: DCMotor, w: float, i: float, U: float, h: float, substeps: int = 8,
                  load_torque: float = 0.0) -> tuple[float, float]:
    """RK4 of (2.41)-(2.44) in the voltage U over h (J+/J- by (2.44)), a load torque."""

    def f(s):
        torque = motor.Kt * s[1] - motor.b * s[0] - load_torque
        J = motor.J_plus if s[0] * torque >= 0.0 else motor.J_minus
        wd = torque / J
        if s[0] <= 0.0 and wd < 0.0:
            wd = 0.0
        return np.array([wd, (-motor.R * s[1] + U - motor.Ke * s[0]) / motor.L])

    x, dt = np.array([w, i]), h / substeps
    for _ in range(substeps):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        x[0] = max(x[0], 0.0)
    return float(x[0]), float(x[1])


def steady_current(motor: DCMotor, w: float, load_torque: float = 0.0) -> float:
    return (motor.b * w + load_torque) / motor.Kt


def simulate(controller, reference: np.ndarray, h: float, params="crazyflie2", w0: float = 0.0,
             load_torque: np.ndarray | None = None, noise_std: float = 15.0,
             seed: int = 0) -> dict:
    """Closed loop at the sample period h: the controller sees Omega + v_k (v ~ N(0, noise_std)),
    its voltage is held over the step. Returns speed, voltage and current per sample."""
    motor = get_params(params).motor
    rng = np.random.default_rng(seed)
    n = len(reference)
    load = np.zeros(n) if load_torque is None else np.asarray(load_torque, float)
    w, i = w0, steady_current(motor, w0, float(load[0]))
    speed, volt, cur = np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        speed[k], cur[k] = w, i
        U = controller.update(float(reference[k]), w + noise_std * rng.standard_normal())
        volt[k] = U
        w, i = dc_rotor_step(motor, w, i, U, h, load_torque=float(load[k]))
    return {"speed": speed, "voltage": volt, "current": cur}


def error_norm(r: np.ndarray, x: np.ndarray, h: float, p: float = 1.0) -> float:
    """E_p(r, x) = int (||r(t) - x(t)||_2)^(1/p) dt, (4.5), by the rectangle rule."""
    r = np.asarray(r, float)
    x = np.asarray(x, float)
    d = np.abs(r - x) if r.ndim == 1 else np.linalg.norm(r - x, axis=1)
    return float(np.sum(d ** (1.0 / p)) * h)


def relative_error_norms(values: dict[str, float]) -> dict[str, float]:
    """(4.6): each E_p divided by the smallest of the compared ones."""
    best = min(values.values())
    return {k: v / best for k, v in values.items()}


def open_loop_voltage(w: float, params="crazyflie2") -> float:
    """The static voltage of a speed on Table A.2 (Omega / G)."""
    return w / static_gain(get_params(params).motor)
