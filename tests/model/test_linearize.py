"""Linearisations (A.62), (A.65), controllability (2.53) and discretisation (2.59)-(2.60).
Parameter set: crazyflie2."""

import numpy as np
from scipy.integrate import solve_ivp

from gcs.model import get_params
from gcs.model import linearize as lin
from gcs.model.discretize import discretize, quaternion_state_space
from gcs.model.rigid_body import quaternion_dynamics, tait_bryan_dynamics
from gcs.model.rotation import euler_to_quat, quat_normalize, quat_to_euler

P = get_params("crazyflie2")
rng = np.random.default_rng(11)


def test_hover_tait_bryan_matches_numerical_jacobian():
    A, B = lin.hover_tait_bryan(P)
    x0, u0 = np.zeros(12), np.array([P.weight, 0, 0, 0])
    An, Bn = lin.numerical_jacobian(lambda x, u: tait_bryan_dynamics(x, u, P), x0, u0)
    np.testing.assert_allclose(A, An, atol=1e-6)
    np.testing.assert_allclose(B, Bn, rtol=1e-6, atol=1e-6)
    assert lin.controllability_rank(A, B) == 12


def test_quaternion_linearisation_matches_numerical_jacobian_at_random_states():
    for drag in (False, True):
        for _ in range(25):
            x0 = np.concatenate([rng.normal(size=3), rng.normal(size=3), quat_normalize(rng.normal(size=4)), rng.normal(size=3) * 3])
            u0 = np.array([rng.uniform(0.1, 0.5), *rng.normal(size=3) * 1e-5])
            A, B = lin.quaternion(x0, u0, P, drag=drag)
            f = lambda x, u: _quat_dyn_unnormalised(x, u, drag)  # noqa: E731
            An, Bn = lin.numerical_jacobian(f, x0, u0)
            scale = np.maximum(np.abs(An).max(axis=1, keepdims=True), 1e-9)
            np.testing.assert_allclose(A / scale, An / scale, atol=1e-6)
            np.testing.assert_allclose(B, Bn, rtol=1e-6, atol=1e-9)


def _quat_dyn_unnormalised(x, u, drag):
    """(2.39) with R{q} of (A.42) used on the raw q, as the linearisation is."""
    from gcs.model.rigid_body import E3
    from gcs.model.rotation import quat_multiply, quat_to_matrix

    q, w, v = x[6:10], x[10:13], x[3:6]
    R = quat_to_matrix(q)
    acc = R @ E3 * u[0] / P.mass - P.gravity * E3
    if drag:
        acc = acc - R @ P.drag @ R.T @ v / P.mass
    return np.concatenate([v, acc, 0.5 * quat_multiply(q, np.r_[0.0, w]), np.linalg.solve(P.inertia, u[1:] - np.cross(w, P.inertia @ w))])


def test_quaternion_model_has_rank_12_of_13():
    """Section 2.4: the quaternion model is not fully controllable (rank 12 != 13)."""
    x0 = np.concatenate([np.zeros(6), [1, 0, 0, 0], np.zeros(3)])
    A, B = lin.quaternion(x0, np.array([P.weight, 0, 0, 0]), P)
    assert lin.controllability_rank(A, B) == 12


def test_gimbal_guard_restores_controllability_near_singularity():
    """Close to cos(theta) = 0 the linearised Tait-Bryan model loses rank (numerically,
    (2.54)); evaluating J at the guarded pitch (2.24) restores it."""
    x0 = np.concatenate([np.zeros(6), [0.2, np.pi / 2 - 1e-4, 0.3], [0.3, 0.2, -0.1]])
    u0 = np.array([0.3, 0, 0, 0])
    A, B = lin.tait_bryan(x0, u0, P)
    Ag, Bg = lin.tait_bryan(x0, u0, P, theta_feasible=np.arccos(0.2), eps=0.2)
    assert lin.controllability_rank(A, B) < 12
    assert lin.controllability_rank(Ag, Bg) == 12


def test_controllability_experiment_2_54_small():
    from gcs.model.controllability import full_rank_fraction

    plain = full_rank_fraction(4000, P, guard_eps=None, seed=1)
    guarded = full_rank_fraction(4000, P, guard_eps=0.2, seed=1)
    assert 0.8 < plain["fraction_full_rank"] < 0.97  # thesis: about 0.9
    assert plain["deficient_near_singularity"] > 0.9  # the losses sit at cos(theta) ~ 0
    assert guarded["fraction_full_rank"] > plain["fraction_full_rank"] + 0.03


def test_discretisation_of_linear_system_against_ode():
    A, B = lin.hover_tait_bryan(P)
    G = np.zeros(12)
    G[5] = -P.gravity
    h = 1 / 60
    x0, u = rng.normal(size=12) * 0.1, np.array([P.weight * 1.1, 1e-6, -1e-6, 1e-7])
    ref = solve_ivp(lambda t, x: A @ x + B @ u + G, (0, h), x0, rtol=1e-12, atol=1e-14).y[:, -1]
    for method, tol in (("exact", 1e-10), ("first-order", 5e-2)):
        Phi, Gam, Psi = discretize(A, B, G, h, method)
        err = np.abs(Phi @ x0 + Gam @ u + Psi - ref).max()
        assert err < tol, (method, err)


def _fig27_rotor_speeds(t):
    """Figure 2.7: rotor speeds near hover varied by sinusoid splines on four intervals."""
    w = np.full(4, np.sqrt(P.weight / (4 * P.k)))
    s = np.sin(2 * np.pi * (t % 0.5) / 0.5)
    if t < 0.5:
        w = w + 20 * s
    elif t < 1.0:
        w[[1, 3]] += 20 * s * np.array([1, -1])
    elif t < 1.5:
        w[[0, 2]] += 20 * s * np.array([1, -1])
    elif t < 2.0:
        w[[1, 3]] += 15
        w[[0, 2]] -= 15
    return w


def test_discrete_quaternion_model_at_60hz_follows_continuous_model():
    """Figure 2.7: the state-dependent form (A.58) discretised at 60 Hz (first order and
    exact) against the continuous model integrated by an ODE solver, open loop."""
    from gcs.model.rotors import wrench_from_rotor_speeds

    u_of = lambda t: wrench_from_rotor_speeds(_fig27_rotor_speeds(t), P)  # noqa: E731
    x0 = np.concatenate([np.zeros(6), [1, 0, 0, 0], np.zeros(3)])
    h, steps = 1 / 60, 120
    cont = solve_ivp(lambda t, x: quaternion_dynamics(x, u_of(np.floor(t / h + 1e-9) * h), P), (0, h * steps), x0,
                     t_eval=np.arange(steps + 1) * h, rtol=1e-10, atol=1e-12, max_step=h / 4)
    errors = {}
    for method in ("first-order", "exact"):
        x = x0.copy()
        worst_v = worst_eta = 0.0
        for k in range(steps):
            A, B, G = quaternion_state_space(x, P)
            Phi, Gam, Psi = discretize(A, B, G, h, method)
            x = Phi @ x + Gam @ u_of(k * h) + Psi
            x[6:10] = quat_normalize(x[6:10])
            ref = cont.y[:, k + 1]
            worst_v = max(worst_v, np.abs(x[3:6] - ref[3:6]).max())
            worst_eta = max(worst_eta, np.abs(quat_to_euler(x[6:10]) - quat_to_euler(ref[6:10] / np.linalg.norm(ref[6:10]))).max())
        errors[method] = (worst_v, worst_eta)
    # both follow the continuous response closely over 2 s (figure 2.7)
    for method, (ev, ee) in errors.items():
        assert ev < 0.1 and ee < 0.02, (method, ev, ee)
    assert errors["exact"][1] <= errors["first-order"][1] * 1.01
