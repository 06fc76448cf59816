"""Position and attitude from camera observations (thesis 6.3, Appendix C.4).

Cameras without depth: the marker lies on the lines l_i = c_i + t n_i; the point closest
to all of them in least squares, (6.29)-(6.34), (C.33)-(C.42):

    J(p) = sum_i (c_i - p)^T P_i (c_i - p),   P_i = I - n_i n_i^T      (6.30), (C.38)
    A = sum_i P_i,  b = sum_i P_i c_i,  p = A^-1 b                      (6.33)-(6.34)

Thesis erratum: (6.31)/(C.39) and the b of (6.33)/(C.41) drop the sum over i: the
gradient is -2 sum_i P_i (c_i - p) and b = sum_i P_i c_i (with one P_i c_i the solution
is not the least-squares point; tests/mocap/test_mocap.py checks both forms against a
numerical minimiser of J). (6.32)/(C.40)'s Hessian 2 sum_i P_i is only semidefinite:
each P_i is singular along its own n_i, so A is invertible only when the lines are not
all parallel; A being square and symmetric, the pseudo-inverse of (6.34) is A^-1 when it
exists. We refuse a solution whose A has a smallest eigenvalue below MIN_EIG per line
(near-parallel lines, the thesis's warning about two cameras).

Covariance: a pixel error sigma_px moves line i at the point by r_i sigma_px / f
perpendicular to n_i (r_i the range), i.e. covariance s_i^2 P_i, so
Cov(p) = A^-1 (sum_i s_i^2 P_i) A^-1 for the unweighted solution.

Depth cameras (6.28): p = (1/N) sum_i (c_i + d_i n_i). Thesis erratum: a disparity
(Kinect) image holds the depth along the optical axis, not the range along the ray; the
point is c_i + d_i n_i / (n_i^T n_cal_i) (with d_i taken as a range, a point at the edge
of a 57 degree image lies 1/cos(28.5) - 1 = 14 % too far).

Attitude (not in the thesis, which tracks one point): the pose (R, p) that best maps the
body constellation b_k onto the triangulated markers m_k in least squares,
min sum_k |R b_k + p - m_k|^2, solved in closed form by the SVD of the cross-covariance
(the orthogonal Procrustes problem): H = sum_k (b_k - b_bar)(m_k - m_bar)^T = U S V^T,
R = V diag(1, 1, det(V U^T)) U^T, p = m_bar - R b_bar. At least three markers."""

from __future__ import annotations

import numpy as np

MIN_EIG = 1e-3  # smallest eigenvalue of A / N: lines within ~2 degrees of parallel


def triangulate(centres, rays, sigmas=None):
    """(p, cov) of the least-squares point of the lines c_i + t n_i (6.33)-(6.34), or
    (None, None) when fewer than two lines or near-parallel ones. sigmas: the
    perpendicular standard deviation of each line at the point (m), for cov."""
    c = np.atleast_2d(np.asarray(centres, float))
    n = np.atleast_2d(np.asarray(rays, float))
    if len(c) < 2:
        return None, None
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    P = np.eye(3)[None] - n[:, :, None] * n[:, None, :]  # P_i = I - n_i n_i^T
    A = P.sum(axis=0)
    b = np.einsum("kij,kj->i", P, c)  # sum_i P_i c_i (erratum: the sum)
    if np.linalg.eigvalsh(A)[0] < MIN_EIG * len(c):
        return None, None
    Ainv = np.linalg.inv(A)
    p = Ainv @ b
    cov = None
    if sigmas is not None:
        s2 = np.asarray(sigmas, float) ** 2
        cov = Ainv @ np.einsum("k,kij->ij", s2, P) @ Ainv
    return p, cov


def triangulate_thesis_b(centres, rays):
    """(6.33) as printed, b = P_i c_i without the sum (of the last line): kept for the
    erratum test only."""
    c = np.atleast_2d(np.asarray(centres, float))
    n = np.atleast_2d(np.asarray(rays, float))
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    P = np.eye(3)[None] - n[:, :, None] * n[:, None, :]
    return np.linalg.solve(P.sum(axis=0), P[-1] @ c[-1])


def depth_point(centre, ray, n_cal, depth) -> np.ndarray:
    """The point a depth camera sees along `ray` at optical-axis depth `depth` (6.28,
    with the erratum)."""
    ray = np.asarray(ray, float) / np.linalg.norm(ray)
    return np.asarray(centre, float) + depth * ray / float(np.dot(ray, n_cal))


def depth_mean(points, sigmas=None):
    """(6.28): the mean of the depth cameras' points, and its covariance from each
    point's isotropic sigma (m) when given."""
    pts = np.atleast_2d(np.asarray(points, float))
    p = pts.mean(axis=0)
    cov = None
    if sigmas is not None:
        cov = np.eye(3) * float(np.sum(np.asarray(sigmas, float) ** 2)) / len(pts) ** 2
    return p, cov


def fit_pose(body, world):
    """(R, p) minimising sum_k |R b_k + p - m_k|^2 (orthogonal Procrustes), or (None,
    None) with fewer than three markers or collinear ones."""
    b = np.atleast_2d(np.asarray(body, float))
    m = np.atleast_2d(np.asarray(world, float))
    if len(b) < 3:
        return None, None
    bb, mb = b.mean(axis=0), m.mean(axis=0)
    H = (b - bb).T @ (m - mb)
    U, S, Vt = np.linalg.svd(H)
    if S[1] < 1e-9 * max(S[0], 1e-300):  # collinear: a rotation about their line is free
        return None, None
    d = np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, mb - R @ bb


def attitude_variance(body, marker_var: float) -> float:
    """About each axis, the variance (rad^2) of the fitted rotation from markers of
    variance marker_var (m^2): marker_var / sum_k |b_k - b_bar|^2 (first order, the
    constellation's spread taken as isotropic)."""
    b = np.atleast_2d(np.asarray(body, float))
    spread = float(np.sum((b - b.mean(axis=0)) ** 2))
    return 1.5 * marker_var / spread if spread > 0 else float("nan")
