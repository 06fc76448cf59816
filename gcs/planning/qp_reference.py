"""Independent high-accuracy solves of the minimum-snap problems, to measure the
fast solvers of `gcs.planning.minsnap` against (bench and tests).

Different on purpose from the fast path: the physical-time monomial basis
(P(t) = sum p_i t^i, the thesis's own (3.45)), the cost matrix (3.46) written out in
physical time, a dense KKT matrix equilibrated by rows and columns, LAPACK LU in
float64 and iterative refinement with residuals in extended precision (np.longdouble).
Inequalities (corridors) by a primal active-set method on that solver, started from
a given guess of the active set; the result is certified by the KKT conditions
(primal feasibility, non-negative multipliers), not by trust in the guess.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla


def _falling(i, r):
    return math.perm(i, r) if i >= r else 0


def physical_cost(T: float, degree: int, order: int = 4) -> np.ndarray:
    n = degree + 1
    Q = np.zeros((n, n))
    for i in range(order, n):
        for j in range(order, n):
            e = i + j - 2 * order + 1
            Q[i, j] = _falling(i, order) * _falling(j, order) * T**e / e
    return Q


def physical_row(t: float, r: int, degree: int) -> np.ndarray:
    return np.array([_falling(i, r) * t ** (i - r) if i >= r else 0.0 for i in range(degree + 1)])


def equality_rows(durations, knots, fixed, degree, continuity, rest):
    """Dense (A, b) in physical coefficients for one axis."""
    T = np.asarray(durations, float)
    K, n = T.size, degree + 1
    rows, rhs = [], []

    def row(entries, value):
        v = np.zeros(K * n)
        for k, vec in entries:
            v[k * n : (k + 1) * n] += vec
        rows.append(v)
        rhs.append(value)

    for r in range(rest + 1):
        row([(0, physical_row(0.0, r, degree))], knots[0] if r == 0 else 0.0)
    for j in range(1, K):
        if fixed[j]:
            row([(j - 1, physical_row(T[j - 1], 0, degree))], knots[j])
            row([(j, physical_row(0.0, 0, degree))], knots[j])
        for r in range(1 if fixed[j] else 0, continuity + 1):
            row([(j - 1, physical_row(T[j - 1], r, degree)), (j, -physical_row(0.0, r, degree))], 0.0)
    for r in range(rest + 1):
        row([(K - 1, physical_row(T[-1], r, degree))], knots[K] if r == 0 else 0.0)
    return np.array(rows), np.array(rhs)


def refined_kkt_solve(H, A, g, b, iters=6):
    """min 1/2 x^T H x + g^T x s.t. A x = b, by the equilibrated dense KKT system with
    extended-precision iterative refinement. Returns (x, lambda)."""
    N, m = H.shape[0], A.shape[0]
    K = np.zeros((N + m, N + m))
    K[:N, :N] = H
    K[:N, N:] = A.T
    K[N:, :N] = A
    rhs = np.r_[-g, b]
    d = 1.0 / np.sqrt(np.maximum(np.abs(K).max(axis=1), 1e-300))  # symmetric equilibration
    for _ in range(3):
        Ks = d[:, None] * K * d[None, :]
        d = d / np.sqrt(np.maximum(np.abs(Ks).max(axis=1), 1e-300))
    Ks = d[:, None] * K * d[None, :]
    lu = sla.lu_factor(Ks)
    Kl = K.astype(np.longdouble)
    rl = rhs.astype(np.longdouble)
    z = np.zeros(N + m, np.longdouble)
    for _ in range(iters):
        res = rl - Kl @ z
        dz = sla.lu_solve(lu, (d * res.astype(float))) * d
        z = z + dz.astype(np.longdouble)
        if np.abs(dz).max() <= 1e-18 * max(1.0, float(np.abs(z).max())):
            break
    return np.asarray(z[:N], float), np.asarray(z[N:], float)


def solve_equality(knots, durations, fixed, degree=7, continuity=4, rest=4) -> np.ndarray:
    """Physical coefficients (K, A, n) for every axis of `knots` (K+1, A)."""
    knots = np.asarray(knots, float)
    T = np.asarray(durations, float)
    K, n = T.size, degree + 1
    H = np.zeros((K * n, K * n))
    for k in range(K):
        H[k * n : (k + 1) * n, k * n : (k + 1) * n] = 2 * physical_cost(T[k], degree)
    out = np.zeros((K, knots.shape[1], n))
    for ax in range(knots.shape[1]):
        A, b = equality_rows(T, knots[:, ax], fixed, degree, continuity, rest)
        x, _ = refined_kkt_solve(H, A, np.zeros(K * n), b)
        out[:, ax] = x.reshape(K, n)
    return out


def solve_corridor(knots, durations, fixed, corridors, samples, degree=7, continuity=4, rest=4,
                   active_guess=None, max_iter=200, tol=1e-9):
    """Primal active-set method over x, y, z jointly; returns (coeffs (K,3,n), info)."""
    knots = np.asarray(knots, float)[:, :3]
    T = np.asarray(durations, float)
    K, n = T.size, degree + 1
    N1 = K * n
    H1 = np.zeros((N1, N1))
    for k in range(K):
        H1[k * n : (k + 1) * n, k * n : (k + 1) * n] = 2 * physical_cost(T[k], degree)
    H = sla.block_diag(H1, H1, H1)
    Aes, bes = zip(*(equality_rows(T, knots[:, ax], fixed, degree, continuity, rest) for ax in range(3)))
    Aeq = sla.block_diag(*Aes)
    beq = np.concatenate(bes)
    taus = np.arange(1, samples + 1) / (samples + 1)
    G, h = [], []
    for k, (Hk, hk) in enumerate(corridors):
        for tau in taus:
            e = physical_row(tau * T[k], 0, degree)
            for f in range(len(hk)):
                v = np.zeros(3 * N1)
                for ax in range(3):
                    v[ax * N1 + k * n : ax * N1 + (k + 1) * n] = Hk[f][ax] * e
                G.append(v)
                h.append(hk[f])
    G, h = np.array(G), np.array(h)
    active = set() if active_guess is None else set(int(i) for i in active_guess)
    g0 = np.zeros(3 * N1)
    for it in range(max_iter):
        act = sorted(active)
        A = np.vstack([Aeq, G[act]]) if act else Aeq
        b = np.r_[beq, h[act]] if act else beq
        x, lam = refined_kkt_solve(H, A, g0, b)
        mu = lam[Aeq.shape[0] :]  # H x + G_act^T mu = 0: mu >= 0 at the optimum
        slack = G @ x - h
        scale = max(1.0, float(np.abs(h).max()))
        viol = int(np.argmax(slack))
        if slack[viol] > tol * scale:
            active.add(viol)
            continue
        if act and mu.min() < -1e-10 * max(1.0, float(np.abs(mu).max())):
            active.discard(act[int(np.argmin(mu))])
            continue
        coeffs = x.reshape(3, K, n).transpose(1, 0, 2)
        return coeffs, {"iterations": it + 1, "active": len(act), "max_slack": float(slack.max())}
    raise RuntimeError("active-set reference did not converge")
