"""Smoothed point holds, thesis (3.36)-(3.41): the on-board filter, simulated here
for the preview.

A point sequence (each point held for its time) is a sum of steps; the n-th order
low-pass G(s) = a^n / (s + a)^n (3.37) with unit static gain, stacked with s^4..s^0
into the SIMO filter F(s) (3.39), gives the smoothed position and its first four
derivatives (n = 5 makes s^4 G strictly proper, so snap is finite). Realised as n
cascaded first-order lags (states x_1..x_n, y = x_n, y^(r) = C_r x), discretised with
Tustin's approximation at step h (3.39)-(3.40). The filter starts at rest on the first
point (the thesis's x(0) = x'(0) = ... = 0 in deviation from it).
Defaults n = 5, a = 7.5, h = 0.02 s (thesis); (3.41) claims |acceleration| < 10 m/s^2
for reference changes within the unit cube, tested in tests/planning/test_segments.py.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete

from gcs.facts import FACTS

N_ORDER = 5
A_POLE, H_STEP = float(FACTS["acceptance"]["smooth_a"]), float(FACTS["acceptance"]["smooth_h"])  # the HOLD filter the vehicle runs


def continuous_filter(n: int = N_ORDER, a: float = A_POLE):
    """State space (A, B, C (5, n), D) of F(s) = G(s) [1, s, s^2, s^3, s^4]^T."""
    if n < 5:
        raise ValueError("n >= 5 keeps s^4 G(s) strictly proper (finite snap)")
    A = np.zeros((n, n))
    for i in range(n):
        A[i, i] = -a
        if i:
            A[i, i - 1] = a
    B = np.zeros((n, 1))
    B[0, 0] = a
    C = np.zeros((5, n))
    row = np.zeros(n)
    row[-1] = 1.0
    for r in range(5):  # y^(r) = row A^r x (as long as r < n, no feed-through)
        C[r] = row
        row = row @ A
    return A, B, C, np.zeros((5, 1))


def discrete_filter(n: int = N_ORDER, a: float = A_POLE, h: float = H_STEP):
    """Tustin (bilinear) discretisation of F(s), (3.39)."""
    Ad, Bd, Cd, Dd, _ = cont2discrete(continuous_filter(n, a), h, method="bilinear")
    return Ad, Bd, Cd, Dd


def smooth_points(points, hold_times, n: int = N_ORDER, a: float = A_POLE, h: float = H_STEP):
    """Run the filter over the held points: returns (t (N,), derivs (5, N, A)),
    position and derivatives 1..4 at t = 0, h, 2h, ... (3.40)."""
    P = np.atleast_2d(np.asarray(points, float))
    holds = np.asarray(hold_times, float)
    steps = np.maximum(1, np.rint(holds / h).astype(int))
    u = np.repeat(P, steps, axis=0)  # (N, A) reference held piecewise
    Ad, Bd, Cd, Dd = discrete_filter(n, a, h)
    N, nA = u.shape
    x = np.tile(np.linalg.solve(np.eye(n) - Ad, Bd), (1, nA)) * P[0]  # steady state on the first point
    out = np.empty((5, N, nA))
    for k in range(N):
        out[:, k] = Cd @ x + Dd @ u[k][None, :]
        x = Ad @ x + Bd @ u[k][None, :]
    return np.arange(N) * h, out
