"""The controllability experiment of (2.54): how often a random linearisation of the
Tait-Bryan model (2.22) is fully controllable, with and without the gimbal guard
(2.24). eta ~ U(0, 2 pi), eta_dot ~ U(-1, 1), T ~ U(0.1, 0.5), zero torques."""

from __future__ import annotations

import numpy as np

from gcs.model.linearize import controllability_rank
from gcs.model.params import get_params
from gcs.model.rigid_body import TE, tait_bryan_dynamics


def sample_states(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 12))
    x[:, TE] = rng.uniform(0.0, 2 * np.pi, (n, 3))
    x[:, 9:12] = rng.uniform(-1.0, 1.0, (n, 3))
    u = np.zeros((n, 4))
    u[:, 0] = rng.uniform(0.1, 0.5, n)
    return x, u


def feasible_pitch(theta: np.ndarray, eps: float) -> np.ndarray:
    """The pitch the guard (2.24) holds in place of theta: theta itself where
    |cos(theta)| > eps, else the edge of the band on theta's side of the singularity
    (the last feasible value a trajectory entering the band would have had)."""
    c = np.cos(theta)
    # nearest angle with |cos| = eps: the band is centred on pi/2 + n pi
    centre = np.pi / 2 + np.pi * np.round((theta - np.pi / 2) / np.pi)
    half = np.arcsin(eps)  # |cos(centre +- half)| = sin(half) = eps
    edge = centre + np.where(theta >= centre, half, -half)
    return np.where(np.abs(c) > eps, theta, edge)


def batched_jacobians(x, u, params, guard_eps: float | None, h: float = 1e-6):
    """A, B of (2.22) at each sample by central differences (batched)."""
    p = get_params(params)
    theta_f = None if guard_eps is None else feasible_pitch(x[:, 7], guard_eps)
    eps = 0.1 if guard_eps is None else guard_eps

    def f(xx, uu):
        return tait_bryan_dynamics(xx, uu, p, drag=True, theta_feasible=theta_f, eps=eps)

    n = x.shape[0]
    A = np.empty((n, 12, 12))
    B = np.empty((n, 12, 4))
    for i in range(12):
        d = np.zeros(12)
        d[i] = h
        A[:, :, i] = (f(x + d, u) - f(x - d, u)) / (2 * h)
    for i in range(4):
        d = np.zeros(4)
        d[i] = h if i == 0 else h * 1e-3  # torques are ~1e-6 N m
        B[:, :, i] = (f(x, u + d) - f(x, u - d)) / (2 * d[i])
    return A, B


def full_rank_fraction(n: int = 100_000, params="crazyflie2", guard_eps: float | None = None,
                       criterion: str = "raw", seed: int = 0, chunk: int = 10_000) -> dict:
    """Fraction of n random linearisations with rank 12, and where the others lie."""
    x, u = sample_states(n, seed)
    full = np.empty(n, dtype=bool)
    for s in range(0, n, chunk):
        A, B = batched_jacobians(x[s : s + chunk], u[s : s + chunk], params, guard_eps)
        full[s : s + chunk] = controllability_rank(A, B, criterion) == 12
    near = np.abs(np.cos(x[:, 7])) < 0.2
    deficient = ~full
    return {
        "fraction_full_rank": float(full.mean()),
        "deficient_near_singularity": float((deficient & near).sum() / max(deficient.sum(), 1)),
    }
