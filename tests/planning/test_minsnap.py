"""Minimum-snap (3.45)-(3.52): conditions hold, the optimum matches an independent
high-accuracy solve, corridors are respected, degree and continuity are configurable."""

import numpy as np
import pytest

from gcs.planning import corridors as cor
from gcs.planning import minsnap as ms
from gcs.planning import qp_reference as ref
from gcs.trajectory import Trajectory


def traj_of(phys, T):
    K, A, n = phys.shape
    c = np.zeros((K, 4, n))
    c[:, :A] = phys
    return Trajectory(T, c)


def max_dev(p1, p2, T, n=4001):
    a, b = traj_of(p1, T), traj_of(p2, T)
    t = np.linspace(0, a.duration, n)
    return np.linalg.norm(a.evaluate(t, 0)[0, :, :3] - b.evaluate(t, 0)[0, :, :3], axis=1).max()


def random_leg(K, seed, spread=(0.2, 4.0)):
    rng = np.random.default_rng(seed)
    knots = np.cumsum(rng.normal(0, 1, (K + 1, 3)), 0)
    T = rng.uniform(*spread, K)
    return ms.Leg(knots, T, np.ones(K + 1, bool))


def test_conditions_hold_and_match_reference():
    leg = random_leg(12, 1)  # durations spread 20x: T^-7 weights spread 1e9
    c = ms.solve_equality(leg)
    p = ms.to_physical(c, leg.durations)
    tr = traj_of(p, leg.durations)
    # waypoints hit, rest at both ends up to snap, continuity up to snap
    np.testing.assert_allclose(tr.evaluate(tr.starts, 0)[0, :, :3], leg.knots, atol=1e-9)
    ends = tr.evaluate(np.array([0.0, tr.duration]), 4)
    assert np.abs(ends[1:, :, :3]).max() < 1e-8
    eps = 1e-7
    inner = tr.starts[1:-1]
    jumps = tr.evaluate(inner + eps, 4)[:, :, :3] - tr.evaluate(inner - eps, 4)[:, :, :3]
    assert np.abs(jumps[:5]).max() < 1e-3  # snap and below continuous
    pr = ref.solve_equality(leg.knots, leg.durations, leg.fixed)
    assert max_dev(p, pr, leg.durations) < 1e-8


def test_optimum_beats_perturbations():
    # the cost at the optimum is below any feasible perturbation (null-space moves)
    leg = random_leg(6, 2)
    c = ms.solve_equality(leg)
    A, Q = ms.equality_parts(leg)
    u, s, vt = np.linalg.svd(A)
    N = vt[A.shape[0]:].T
    x = c[:, 0].reshape(-1)
    J = x @ Q @ x
    rng = np.random.default_rng(0)
    for _ in range(20):
        y = x + N @ rng.normal(0, 0.1, N.shape[1])
        assert np.abs(A @ y - A @ x).max() < 1e-9
        assert y @ Q @ y > J


def test_degree_and_continuity_configurable():
    leg = random_leg(5, 3)
    c9 = ms.solve_equality(leg, degree=9, continuity=4)
    p9 = ms.to_physical(c9, leg.durations)
    pr = ref.solve_equality(leg.knots, leg.durations, leg.fixed, degree=9)
    assert max_dev(p9, pr, leg.durations) < 1e-8
    # degree 7 with continuity up to the 6th derivative: more conditions than unknowns
    with pytest.raises(ms.InfeasibleSpline):
        ms.solve_equality(ms.Leg(leg.knots[:2], leg.durations[:1], np.ones(2, bool)))
    # a free knot gives back the freedom
    knots = np.array([[0, 0, 0], [0.5, 0, 0], [1, 0, 0.0]])
    c = ms.solve_equality(ms.Leg(knots, np.array([1.0, 1.0]), np.array([True, False, True])))
    assert np.isfinite(c).all()


def test_corridor_qp_matches_active_set_reference_and_stays_inside():
    K = 8
    kn = np.zeros((K + 1, 3))
    kn[:, 0] = np.arange(K + 1)
    kn[1::2, 1] = 1.0
    kn[:, 2] = 1.0
    lo, hi = [], []
    for k in range(K):
        if k % 2:
            lo.append([k - 0.5, 1.05, 0]), hi.append([k + 0.5, 2, 2])
        else:
            lo.append([k - 0.5, -1, 0]), hi.append([k + 0.5, -0.05, 2])
    lo, hi = np.array(lo, float), np.array(hi, float)
    corr = [cor.segment_corridor(kn[k], kn[k + 1], lo, hi, [-5, -5, -5], [20, 5, 5]) for k in range(K)]
    T = np.random.default_rng(4).uniform(0.3, 1.5, K)
    leg = ms.Leg(kn, T, np.ones(K + 1, bool), corr)
    c0 = ms.solve_equality(leg)
    assert ms.max_violation(leg, c0) > 0.05  # the equality optimum leaves the corridor
    c, info = ms.solve_corridor(leg, c0=c0)
    assert ms.max_violation(leg, c) <= 1e-8
    pr, rinfo = ref.solve_corridor(kn, T, leg.fixed, corr, 10, active_guess=info["active"])
    assert rinfo["max_slack"] <= 1e-9
    assert max_dev(ms.to_physical(c, T), pr, T) < 1e-6
    # the reference certifies its own answer: a wrong guess of the active set (none)
    # is repaired or refused, never returned as optimal
    try:
        pr0, _ = ref.solve_corridor(kn, T, leg.fixed, corr, 10, max_iter=300)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        pass
    else:
        assert max_dev(pr0, pr, T) < 1e-7


def test_separating_halfspace():
    lo, hi = np.array([0.0, 0, 0]), np.array([1.0, 1, 1])
    u, c = cor.separating_halfspace(np.array([-1.0, 2, 0.5]), np.array([2.0, 2, 0.5]), lo, hi)
    assert u @ np.array([-1.0, 2, 0.5]) <= c + 1e-12 and u @ np.array([2.0, 2, 0.5]) <= c + 1e-12
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)])
    assert (corners @ u >= c - 1e-12).all()
    assert cor.separating_halfspace(np.array([-1.0, 0.5, 0.5]), np.array([2.0, 0.5, 0.5]), lo, hi) is None


def _zigzag_leg(K, T):
    kn = np.zeros((K + 1, 3))
    kn[:, 0] = np.arange(K + 1)
    kn[1::2, 1] = 1.0
    kn[:, 2] = 1.0
    lo = np.array([[k - 0.5, 1.05, 0] if k % 2 else [k - 0.5, -1, 0] for k in range(K)], float)
    hi = np.array([[k + 0.5, 2, 2] if k % 2 else [k + 0.5, -0.05, 2] for k in range(K)], float)
    corr = [cor.segment_corridor(kn[k], kn[k + 1], lo, hi, [-5, -5, -5], [K + 5, 5, 5]) for k in range(K)]
    return ms.Leg(kn, np.asarray(T, float), np.ones(K + 1, bool), corr)


def test_corridor_dual_active_set_certifies_kkt_with_spread_durations():
    # durations over a decade and a half (T^-7 weights over ~eight decades): the result is
    # the reference's, the multipliers are >= 0, the active rows tight and none broken
    T = np.random.default_rng(7).uniform(0.2, 4.0, 10)
    leg = _zigzag_leg(10, T)
    c, info = ms.solve_corridor(leg)
    assert (info["multipliers"] >= 0).all() and info["multipliers"].size >= 1
    assert info["max_slack"] <= 1e-9 and ms.max_violation(leg, c) <= 1e-9
    assert info["sample_solves"] <= 4 * len(info["active"]) + 4  # sparse: a few solves per active row
    pr, rinfo = ref.solve_corridor(leg.knots, T, leg.fixed, leg.corridors, 10, active_guess=info["active_set"])
    assert rinfo["max_slack"] <= 1e-9 and rinfo["active"] == len(info["active_set"])
    assert max_dev(ms.to_physical(c, T), pr, T) < 1e-6
    # the equality conditions still hold: the knots are met
    phys = ms.to_physical(c, T)
    assert np.allclose(phys[:, :3, 0], leg.knots[:-1], atol=1e-9)


def test_corridor_with_no_feasible_spline_is_refused():
    leg = _zigzag_leg(4, np.ones(4))
    H, h = leg.corridors[1]
    # a face that no point of piece 1 can satisfy beside one it must: x <= 0.5 and x >= 1.5
    leg.corridors[1] = (np.vstack([H, [1.0, 0, 0], [-1.0, 0, 0]]), np.r_[h, 0.5, -1.5])
    with pytest.raises(ms.InfeasibleSpline):
        ms.solve_corridor(leg)
