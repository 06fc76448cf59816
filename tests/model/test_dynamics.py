"""Rigid-body models (2.22), (2.39), the Coriolis matrix, the gimbal guard (2.24) and
the DC rotor model (2.43)-(2.47). Parameter set: crazyflie2 unless named."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gcs.model import get_params
from gcs.model.dc_motor import derivative as dc_derivative
from gcs.model.dc_motor import steady_state_speed
from gcs.model.rigid_body import (
    coriolis_matrix,
    euler_inertia,
    gimbal_guard,
    quaternion_dynamics,
    tait_bryan_dynamics,
)
from gcs.model.rotation import euler_rate_matrix, euler_to_quat, quat_to_euler

P = get_params("crazyflie2")
rng = np.random.default_rng(3)


def test_coriolis_matrix_matches_lagrangian():
    """C eta_dot = J_dot eta_dot - 1/2 d/deta (eta_dot^T J eta_dot), by finite differences."""
    h = 1e-6
    for _ in range(20):
        eta, ed = rng.uniform(-1.2, 1.2, 3), rng.uniform(-2, 2, 3)
        J_dot = (euler_inertia(eta + h * ed, P) - euler_inertia(eta - h * ed, P)) / (2 * h)
        grad = np.array([(ed @ euler_inertia(eta + h * e, P) @ ed - ed @ euler_inertia(eta - h * e, P) @ ed) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(coriolis_matrix(eta, ed, P) @ ed, J_dot @ ed - 0.5 * grad, rtol=1e-6, atol=1e-13)


def _torque(t):
    return np.array([P.weight * 1.02, 3e-6 * np.sin(3 * t), -2e-6 * np.cos(2 * t), 1e-6 * np.sin(t)])


def test_tait_bryan_and_quaternion_models_agree():
    eta0, ed0 = np.array([0.3, -0.2, 0.5]), np.array([0.5, -0.3, 0.2])
    w0 = euler_rate_matrix(eta0) @ ed0
    xq = np.concatenate([[0, 0, 1], [0.2, 0, 0], euler_to_quat(eta0), w0])
    xt = np.concatenate([[0, 0, 1], [0.2, 0, 0], eta0, ed0])
    opts = dict(rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 1.5, 16))
    sq = solve_ivp(lambda t, x: quaternion_dynamics(x, _torque(t), P), (0, 1.5), xq, **opts)
    st = solve_ivp(lambda t, x: tait_bryan_dynamics(x, _torque(t), P), (0, 1.5), xt, **opts)
    np.testing.assert_allclose(sq.y[:3], st.y[:3], atol=1e-7)
    eta_q = quat_to_euler((sq.y[6:10] / np.linalg.norm(sq.y[6:10], axis=0)).T).T
    np.testing.assert_allclose(eta_q, st.y[6:9], atol=1e-7)


def test_thesis_generalised_force_is_wrong_away_from_level():
    """(2.22) as printed uses tau_B as the generalised force; at a tilted attitude the
    angular accelerations it gives differ from Newton-Euler, W^T tau_B does not."""
    eta, ed = np.array([0.6, 0.4, 0.0]), np.zeros(3)
    tau = np.array([1e-6, 0.0, 0.0])
    x = np.concatenate([np.zeros(6), eta, ed])
    ours = tait_bryan_dynamics(x, np.r_[P.weight, tau], P)[9:12]
    J = euler_inertia(eta, P)
    printed = np.linalg.solve(J, tau - coriolis_matrix(eta, ed, P) @ ed)
    # the truth: omega_dot = I^-1 tau, and eta_ddot = W^-1 omega_dot at eta_dot = 0
    truth = np.linalg.solve(euler_rate_matrix(eta), np.linalg.solve(P.inertia, tau))
    np.testing.assert_allclose(ours, truth, rtol=1e-9, atol=1e-15)
    assert np.linalg.norm(printed - truth) > 0.1 * np.linalg.norm(truth)


def test_gimbal_guard_keeps_a_loop_finite():
    """A pitch loop through theta = pi/2 (figure 2.2): with the guard (2.24) the state
    stays finite and cond(J) stays bounded."""
    eps = 0.1
    x = np.concatenate([np.zeros(6), [0.0, 0.0, 0.0], [0.0, 6.0, 0.0]])
    theta_f, h = 0.0, 1e-4
    worst = 0.0
    for k in range(int(1.0 / h)):
        theta = x[7]
        used, theta_f = gimbal_guard(theta, theta_f, eps)
        if used != theta:  # guarded: J at the last feasible pitch
            worst = max(worst, np.linalg.cond(euler_inertia(np.array([x[6], theta_f, x[8]]), P)))
        x = x + h * tait_bryan_dynamics(x, np.array([P.weight, 0, 0, 0]), P, theta_feasible=theta_f, eps=eps)
    assert np.all(np.isfinite(x))
    assert x[7] > np.pi  # it went through the singularity
    assert 0 < worst < 1e4


def test_dc_motor_steady_state_and_asymmetric_inertia():
    motor = P.motor
    w_ss = steady_state_speed(1.0, motor)
    assert 2300 < w_ss < 2600  # full duty: close to the 2500 rad/s limit
    U = motor.U_max

    def run(x0, volt, T=3.0):
        s = solve_ivp(lambda t, x: dc_derivative(x, volt, motor), (0, T), x0, rtol=1e-8, atol=1e-8, max_step=1e-3)
        return s.t, s.y

    t, y = run([0, 0, 0], U)
    assert y[1, -1] == pytest.approx(w_ss, rel=1e-3)
    t_up = t[np.argmax(y[1] > 0.63 * w_ss)]
    t2, y2 = run([0, w_ss, w_ss * motor.b / motor.Kt], 0.0)
    t_down = t2[np.argmax(y2[1] < 0.37 * w_ss)]
    assert t_down > 1.5 * t_up  # J- > J+: the rotor spins down more slowly (figure 2.3)
