"""Discretisation of x_dot = A x + B u + G with zero-order hold, (2.55)-(2.60):
the exponential of the augmented matrix M = [[A, B, G], [0, 0, 0], [0, 0, 0]] holds
Phi, Gamma and Psi. `exact` uses the matrix exponential, `first-order` the truncation
I + M h the thesis uses at 60 Hz."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm


def discretize(A: np.ndarray, B: np.ndarray, G: np.ndarray, h: float, method: str = "exact"):
    """(Phi, Gamma, Psi) with x[k+1] = Phi x[k] + Gamma u[k] + Psi."""
    n, m = B.shape
    M = np.zeros((n + m + 1, n + m + 1))
    M[:n, :n] = A
    M[:n, n : n + m] = B
    M[:n, n + m] = np.asarray(G, dtype=float).reshape(n)
    if method == "exact":
        E = expm(M * h)
    elif method == "first-order":
        E = np.eye(n + m + 1) + M * h
    else:
        raise ValueError(f"unknown discretisation method {method!r} (exact, first-order)")
    return E[:n, :n], E[:n, n : n + m], E[:n, n + m]


def quaternion_state_space(x: np.ndarray, params, drag: bool = True):
    """A(x), B(x), G of the state-dependent form (A.58)-(A.60) of (2.39): A(x) x holds
    the kinematics, drag and gyroscopic terms, B(x) the thrust direction and I^-1."""
    from gcs.model.params import get_params
    from gcs.model.rigid_body import E3, QP, QQ, QV, QW
    from gcs.model.rotation import hat, quat_to_matrix

    p = get_params(params)
    x = np.asarray(x, dtype=float)
    q, w = x[QQ], x[QW]
    R = quat_to_matrix(q / np.linalg.norm(q))
    I = p.inertia
    A = np.zeros((13, 13))
    A[QP, QV] = np.eye(3)
    if drag:
        A[QV, QV] = -R @ p.drag @ R.T / p.mass
    # q_dot = 1/2 Xi(q) w, written as a block acting on omega (A.59)
    A[6, QW] = -0.5 * q[1:]
    A[7:10, QW] = 0.5 * (q[0] * np.eye(3) + hat(q[1:]))
    A[QW, QW] = -np.linalg.inv(I) @ hat(w) @ I
    B = np.zeros((13, 4))
    B[QV, 0] = R @ E3 / p.mass
    B[QW, 1:4] = np.linalg.inv(I)
    G = np.zeros(13)
    G[5] = -p.gravity
    return A, B, G
