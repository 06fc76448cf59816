import numpy as np

from gcs.model.rotation import (
    euler_rate_matrix,
    euler_to_matrix,
    euler_to_quat,
    hat,
    matrix_to_quat,
    quat_continuous,
    quat_multiply,
    quat_rotate,
    quat_to_euler,
    quat_to_matrix,
    vee,
)

rng = np.random.default_rng(7)


def test_conversions_agree_round_trip():
    eta = np.column_stack([rng.uniform(-np.pi, np.pi, 200), rng.uniform(-1.5, 1.5, 200), rng.uniform(-np.pi, np.pi, 200)])
    R = euler_to_matrix(eta)
    q = euler_to_quat(eta)
    np.testing.assert_allclose(quat_to_matrix(q), R, atol=1e-12)
    np.testing.assert_allclose(quat_to_euler(q), eta, atol=1e-9)
    q2 = matrix_to_quat(R)
    np.testing.assert_allclose(np.abs(np.sum(q2 * q, axis=1)), 1.0, atol=1e-12)


def test_matrix_is_body_to_world_zyx():
    # a pure yaw of +90 degrees sends body x to world y
    R = euler_to_matrix(np.array([0.0, 0.0, np.pi / 2]))
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    # a positive pitch tilts body x downwards (z_G component -sin(theta))
    R = euler_to_matrix(np.array([0.0, 0.3, 0.0]))
    assert (R @ [1, 0, 0])[2] < 0


def test_rotate_matches_matrix_and_product_is_hamilton():
    q = matrix_to_quat(euler_to_matrix(rng.normal(size=(20, 3))))
    v = rng.normal(size=(20, 3))
    np.testing.assert_allclose(quat_rotate(q, v), np.einsum("nij,nj->ni", quat_to_matrix(q), v), atol=1e-12)
    i, j, k = np.eye(4)[1], np.eye(4)[2], np.eye(4)[3]
    np.testing.assert_allclose(quat_multiply(i, j), k)  # Hamilton: ij = k


def test_matrix_to_quat_near_180_degrees_is_well_conditioned():
    for axis in np.eye(3):
        R = 2 * np.outer(axis, axis) - np.eye(3)  # rotation by pi
        np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(R)), R, atol=1e-12)


def test_continuous_quaternion_removes_sign_flips():
    q = matrix_to_quat(euler_to_matrix(np.column_stack([np.zeros(100), np.zeros(100), np.linspace(0, 6, 100)])))
    q[::3] *= -1
    c = quat_continuous(q)
    assert np.all(np.sum(c[1:] * c[:-1], axis=1) > 0)


def test_hat_vee_and_euler_rate_matrix():
    v = rng.normal(size=3)
    u = rng.normal(size=3)
    np.testing.assert_allclose(hat(v) @ u, np.cross(v, u))
    np.testing.assert_allclose(vee(hat(v)), v)
    # omega_B = W(eta) eta_dot equals vee(R^T R_dot) by finite differences
    eta, eta_dot, h = rng.normal(size=3) * 0.5, rng.normal(size=3), 1e-6
    R_dot = (euler_to_matrix(eta + h * eta_dot) - euler_to_matrix(eta - h * eta_dot)) / (2 * h)
    np.testing.assert_allclose(vee(euler_to_matrix(eta).T @ R_dot), euler_rate_matrix(eta) @ eta_dot, atol=1e-8)
