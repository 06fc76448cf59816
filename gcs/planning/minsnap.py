"""Minimum-snap polynomial splines after Richter et al., thesis (3.45)-(3.52).

One leg is K polynomial pieces between K + 1 knots, at rest at both ends (derivatives
1..`rest` zero; with snap zero too a hold piece can follow with continuity up to snap),
continuous up to derivative `continuity` (default 4, snap) at inner knots. An inner
knot is either *fixed* (a waypoint: its position is given) or *free* (only continuity).
With the default degree 7 and continuity up to the 6th derivative the feasible set
would be a single point and the cost would do nothing; continuity up to snap leaves
2 free parameters per piece for the cost.

Cost (3.46) with c_4 = 1: J = sum_k int_0^T_k (P_k''''(t))^2 dt, a QP (3.47)-(3.49)
with the boundary and continuity conditions (3.50)-(3.52) as equalities.

Scaling, because the T^-7 weights make the raw problem badly conditioned when piece
durations differ: each piece is written in its normalised time tau = t / T_k, so the
variables are "metres" whatever T_k (c_i = p_i T_k^i); the cost of a piece is then
T_k^-7 c^T Qbar c with one fixed Qbar; the derivative-r rows are multiplied by a local
T^r so that every constraint row has entries of order one. Equality-only problems are
solved by a direct sparse KKT solve (one factorisation, the same matrix for every
axis); corridor problems (linear inequalities at samples) by OSQP, warm-started from
the equality solution and polished. `gcs.planning.qp_reference` solves the same
problems independently to high accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

DEFAULT_DEGREE = 7
DEFAULT_CONTINUITY = 4
COST_ORDER = 4  # snap


class InfeasibleSpline(ValueError):
    """Too few free coefficients for the requested conditions."""


@dataclass
class Leg:
    """Knots (K+1, A), piece durations (K,), which inner knots are fixed, and an
    optional corridor per piece: a list of (H_k (m_k, 3), h_k (m_k,)) with H p <= h."""

    knots: np.ndarray
    durations: np.ndarray
    fixed: np.ndarray  # (K+1,) bool; ends are always fixed
    corridors: list | None = None


def falling(i: int, r: int) -> float:
    return float(math.perm(i, r)) if i >= r else 0.0


def qbar(degree: int, order: int = COST_ORDER) -> np.ndarray:
    """int_0^1 (d^order/dtau^order sum c_i tau^i)^2 dtau = c^T Qbar c."""
    n = degree + 1
    Q = np.zeros((n, n))
    for i in range(order, n):
        for j in range(order, n):
            Q[i, j] = falling(i, order) * falling(j, order) / (i + j - 2 * order + 1)
    return Q


def deriv_row(degree: int, r: int, tau: float) -> np.ndarray:
    """d^r/dtau^r of the basis tau^i at tau (without the T^-r factor)."""
    n = degree + 1
    row = np.zeros(n)
    for i in range(r, n):
        row[i] = falling(i, r) * (tau ** (i - r) if i > r else 1.0)
    return row


@lru_cache(maxsize=None)
def _end_rows(degree: int, r_max: int):
    """deriv_row at tau = 0 and tau = 1 for r = 0..r_max (cached)."""
    e0 = np.array([deriv_row(degree, r, 0.0) for r in range(r_max + 1)])
    e1 = np.array([deriv_row(degree, r, 1.0) for r in range(r_max + 1)])
    return e0, e1


def equality_system(durations, fixed, degree=DEFAULT_DEGREE, continuity=DEFAULT_CONTINUITY, rest=None):
    """Rows of A c = b for one axis, (3.50)-(3.52): (rows, cols, vals) of A and, per
    row, which knot's position is its right-hand side (-1 for zero). Variables: piece k,
    coefficient i at k (degree+1) + i (normalised time). Vectorised over knots."""
    rest = continuity if rest is None else rest
    T = np.asarray(durations, float)
    K = T.size
    n = degree + 1
    fixed = np.asarray(fixed, bool)
    e0, e1 = _end_rows(degree, max(continuity, rest))
    ar = np.arange(n)
    R, C, V, RK = [], [], [], []
    # start at rest: position and derivatives 1..rest at tau = 0
    R.append(np.arange(rest + 1))
    C.append(np.arange(rest + 1))
    V.append(np.array([falling(r, r) for r in range(rest + 1)]))
    RK.append(np.r_[0, np.full(rest, -1)])
    row0 = rest + 1
    j = np.arange(1, K)
    fx = fixed[1:K]
    per = np.where(fx, 2 + continuity, 1 + continuity)  # rows per inner knot
    first = row0 + np.r_[0, np.cumsum(per)[:-1]] if K > 1 else np.zeros(0, int)
    a, b = j - 1, j
    sc = np.minimum(T[a], T[b]) if K > 1 else np.zeros(0)
    rk_inner = np.full(int(per.sum()) if K > 1 else 0, -1)
    # fixed knots: end position of piece a, start position of piece b
    jf = np.nonzero(fx)[0]
    if jf.size:
        R.append(np.repeat(first[jf], n))
        C.append((a[jf][:, None] * n + ar[None, :]).ravel())
        V.append(np.ones(jf.size * n))
        R.append(first[jf] + 1)
        C.append(b[jf] * n)
        V.append(np.ones(jf.size))
        rk_inner[first[jf] - row0] = j[jf]
        rk_inner[first[jf] + 1 - row0] = j[jf]
    for r in range(0, continuity + 1):
        sel = np.nonzero(~fx)[0] if r == 0 else np.arange(K - 1)
        if sel.size == 0:
            continue
        offset = np.where(fx[sel], 2 + (r - 1), r)
        rows = first[sel] + offset
        ka = (sc[sel] / T[a[sel]]) ** r
        kb = (sc[sel] / T[b[sel]]) ** r
        R.append(np.repeat(rows, n))
        C.append((a[sel][:, None] * n + ar[None, :]).ravel())
        V.append((ka[:, None] * e1[r][None, :]).ravel())
        R.append(rows)
        C.append(b[sel] * n + r)
        V.append(-kb * e0[r][r])
    row_end = row0 + (int(per.sum()) if K > 1 else 0)
    RK.append(rk_inner)
    last = (K - 1) * n
    for r in range(rest + 1):
        R.append(np.full(n, row_end + r))
        C.append(last + ar)
        V.append(e1[r].copy())
    RK.append(np.r_[K, np.full(rest, -1)])
    m = row_end + rest + 1
    if m > K * n:
        raise InfeasibleSpline(
            f"{m} conditions on {K * n} coefficients: add pieces (free knots) or lower the continuity"
        )
    rows, cols, vals = np.concatenate(R), np.concatenate(C), np.concatenate(V)
    keep = vals != 0.0
    return rows[keep], cols[keep], vals[keep], np.concatenate(RK).astype(int), m


@lru_cache(maxsize=None)
def _qbar_triplets(degree: int):
    Qb = qbar(degree)
    i, j = np.nonzero(Qb)
    return i, j, Qb[i, j]


def cost_triplets(durations, degree=DEFAULT_DEGREE):
    """Block diagonal (3.49) in normalised variables: weights T_k^-7 divided by their
    largest value (a constant factor does not move the optimum)."""
    T = np.asarray(durations, float)
    w = T ** (-(2 * COST_ORDER - 1))
    w = w / w.max()
    i, j, v = _qbar_triplets(degree)
    n = degree + 1
    base = (np.arange(T.size) * n)[:, None]
    return (base + i).ravel(), (base + j).ravel(), (w[:, None] * v[None, :]).ravel()


def cost_matrix(durations, degree=DEFAULT_DEGREE) -> sp.csc_matrix:
    r, c, v = cost_triplets(durations, degree)
    N = np.asarray(durations).size * (degree + 1)
    return sp.csc_matrix((v, (r, c)), shape=(N, N))


def to_physical(c: np.ndarray, durations) -> np.ndarray:
    """(K, A, n) normalised coefficients -> ascending coefficients in local time."""
    T = np.asarray(durations, float)
    n = c.shape[-1]
    return c / T[:, None, None] ** np.arange(n)[None, None, :]


def solve_equality(leg: Leg, degree=DEFAULT_DEGREE, continuity=DEFAULT_CONTINUITY, rest=None) -> np.ndarray:
    """Direct sparse KKT solve; returns normalised coefficients (K, A, degree+1)."""
    knots = np.asarray(leg.knots, float)
    K, A = knots.shape[0] - 1, knots.shape[1]
    n = degree + 1
    rows, cols, vals, rk, m = equality_system(leg.durations, leg.fixed, degree, continuity, rest)
    qr, qc, qv = cost_triplets(leg.durations, degree)
    N = K * n
    kkt = sp.csc_matrix(
        (np.r_[qv, vals, vals], (np.r_[qr, N + rows, cols], np.r_[qc, cols, N + rows])), shape=(N + m, N + m)
    )
    rhs = np.zeros((K * n + m, A))
    sel = rk >= 0
    rhs[K * n + np.nonzero(sel)[0]] = knots[rk[sel]]
    try:
        x = splu(kkt).solve(rhs)
    except RuntimeError as exc:  # exactly singular: dependent conditions
        raise InfeasibleSpline(f"the conditions do not determine a spline: {exc}") from None
    if not np.all(np.isfinite(x)):
        raise InfeasibleSpline("the conditions do not determine a spline")
    return x[: K * n].reshape(K, n, A).transpose(0, 2, 1)


def sample_taus(samples: int) -> np.ndarray:
    return (np.arange(1, samples + 1)) / (samples + 1)


def corridor_rows(leg: Leg, degree: int, samples: int):
    """Inequalities G x <= h over all three axes: position at `samples` interior
    samples of every piece inside its polytope. x is [axis 0 pieces, axis 1, axis 2]."""
    K = leg.durations.size
    n = degree + 1
    basis = np.array([deriv_row(degree, 0, t) for t in sample_taus(samples)])  # (S, n)
    R, C, V, h = [], [], [], []
    r0 = 0
    ar = np.arange(n)
    for k, (H, hk) in enumerate(leg.corridors):
        H = np.asarray(H, float)
        F = H.shape[0]
        rows = r0 + np.arange(samples * F).reshape(samples, F)  # row of (sample, face)
        for ax in range(3):
            # entries H[f, ax] * basis[s, i] at column (ax K + k) n + i
            R.append(np.broadcast_to(rows[:, :, None], (samples, F, n)).ravel())
            C.append(np.broadcast_to((ax * K + k) * n + ar, (samples, F, n)).ravel())
            V.append((basis[:, None, :] * H[None, :, ax, None]).ravel())
        h.append(np.tile(np.asarray(hk, float), samples))
        r0 += samples * F
    R, C, V = np.concatenate(R), np.concatenate(C), np.concatenate(V)
    keep = V != 0.0
    G = sp.csr_matrix((V[keep], (R[keep], C[keep])), shape=(r0, 3 * K * n))
    return G, np.concatenate(h)


def qp_matrices(leg: Leg, degree=DEFAULT_DEGREE, continuity=DEFAULT_CONTINUITY, rest=None, samples=10):
    """The corridor QP over x, y, z jointly: min x^T P x s.t. Aeq x = beq, G x <= h."""
    knots = np.asarray(leg.knots, float)[:, :3]
    K = knots.shape[0] - 1
    n = degree + 1
    rows, cols, vals, rk, m = equality_system(leg.durations, leg.fixed, degree, continuity, rest)
    A1 = sp.csc_matrix((vals, (rows, cols)), shape=(m, K * n))
    Aeq = sp.block_diag([A1] * 3, format="csc")
    beq = np.zeros(3 * m)
    sel = np.nonzero(rk >= 0)[0]
    for ax in range(3):
        beq[ax * m + sel] = knots[rk[sel], ax]
    P = sp.block_diag([cost_matrix(leg.durations, degree)] * 3, format="csc")
    G, h = corridor_rows(leg, degree, samples)
    return P, Aeq, beq, G, h


def equality_parts(leg: Leg, degree=DEFAULT_DEGREE, continuity=DEFAULT_CONTINUITY, rest=None):
    """Dense per-axis A (m, K n) and the cost matrix Q (K n, K n), normalised variables."""
    K = leg.durations.size
    n = degree + 1
    rows, cols, vals, rk, m = equality_system(leg.durations, leg.fixed, degree, continuity, rest)
    A = np.zeros((m, K * n))
    np.add.at(A, (rows, cols), vals)
    return A, cost_matrix(leg.durations, degree).toarray()


def solve_corridor(leg: Leg, degree=DEFAULT_DEGREE, continuity=DEFAULT_CONTINUITY, rest=None, samples=10,
                   eps=1e-7, c0=None, near=0.05, tol=1e-9) -> tuple[np.ndarray, dict]:
    """Corridor QP by OSQP, on a reduced and whitened problem.

    Every feasible spline is c = c0 + N z with c0 the equality-only optimum and N an
    orthonormal basis of the null space of the (per-axis, shared) equality matrix.
    Because c0 is optimal, N^T Q c0 = 0 and the cost is exactly z^T (N^T Q N) z; with
    N^T Q N = L L^T and w = L^T z it is |w|^2. The QP handed to OSQP is therefore
    min |w|^2 s.t. G N L^-T w <= h - G c0: identity Hessian, no equalities, whatever
    the spread of the T^-7 weights. Returns normalised coefficients (K, 3, n)."""
    import osqp
    import scipy.linalg as sla

    K = leg.durations.size
    n = degree + 1
    if c0 is None:
        c0 = solve_equality(leg, degree, continuity, rest)
    A, Q = equality_parts(leg, degree, continuity, rest)
    m = A.shape[0]
    qf, _ = sla.qr(A.T, mode="full")
    N = qf[:, m:]  # (K n, f)
    Hz = N.T @ Q @ N
    L = np.linalg.cholesky(0.5 * (Hz + Hz.T))
    B = sla.solve_triangular(L, N.T, lower=True).T  # N L^-T, (K n, f)
    f = B.shape[1]
    G, h = corridor_rows(leg, degree, samples)
    G = G.tocsr()
    x0 = np.asarray(c0[:, :3], float).transpose(1, 0, 2).reshape(-1)
    r_all = h - G @ x0
    # constraint generation: the rows near or past their bound at c0, then every row
    # the solution breaks, until it breaks none (exact, usually 1-3 rounds)
    work = np.nonzero(r_all < near)[0]
    Bk = [B] * 3
    total_iter, rounds = 0, 0
    w = np.zeros(3 * f)
    status = "solved"
    while True:
        rounds += 1
        Gw = G[work].toarray()
        M = np.hstack([Gw[:, ax * K * n : (ax + 1) * K * n] @ Bk[ax] for ax in range(3)])
        if len(work):
            solver = osqp.OSQP()
            solver.setup(
                P=sp.identity(3 * f, format="csc"), q=np.zeros(3 * f), A=sp.csc_matrix(M),
                l=np.full(M.shape[0], -np.inf), u=r_all[work], eps_abs=eps, eps_rel=eps, max_iter=20000,
                polishing=True, polish_refine_iter=5, verbose=False, rho=0.5,
            )
            solver.warm_start(x=w)
            res = solver.solve()
            status = res.info.status
            total_iter += int(res.info.iter)
            if res.x is None or not np.all(np.isfinite(res.x)) or status not in ("solved", "solved inaccurate"):
                raise InfeasibleSpline(f"corridor QP: OSQP status {status}")
            w = res.x
        c = np.asarray(c0, float).copy()
        for ax in range(3):
            c[:, ax] = c0[:, ax] + (B @ w[ax * f : (ax + 1) * f]).reshape(K, n)
        x = c[:, :3].transpose(1, 0, 2).reshape(-1)
        slack = G @ x - h
        bad = np.setdiff1d(np.nonzero(slack > tol)[0], work)
        if bad.size == 0 or rounds >= 30:
            break
        work = np.union1d(work, np.nonzero(slack > -near)[0])
    info = {
        "status": status, "iterations": total_iter, "rounds": rounds, "rows": int(len(work)),
        "active": np.nonzero(slack > -1e-7)[0], "max_slack": float(slack.max()),
    }
    return c, info


def max_violation(leg: Leg, c: np.ndarray, samples: int = 10) -> float:
    """Largest H p - h over the corridor samples (<= 0 when inside)."""
    if not leg.corridors:
        return -np.inf
    deg = c.shape[-1] - 1
    taus = sample_taus(samples)
    basis = np.array([deriv_row(deg, 0, t) for t in taus])
    worst = -np.inf
    for k, (H, hk) in enumerate(leg.corridors):
        p = basis @ c[k, :3].T  # (S, 3)
        worst = max(worst, float((p @ np.asarray(H).T - hk).max()))
    return worst
