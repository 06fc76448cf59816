"""Job ordering: the travelling salesman problem with a fixed start, priority classes
and (optionally) an open route, thesis 3.2 (3.31)-(3.35), Algorithm 1.

Representation shared by every solver: a tour is a permutation `t` of the nodes
0..n-1 with the start (node 0) at position 0. Priority classes are ranks 1..K (lower is
more urgent, docs/ARCHITECTURE.md "Mission file"); in every tour the jobs are sorted by class,
so each class occupies a contiguous *priority segment* and every move acts inside one
segment ("priority by local permutations", thesis 3.2). An open route (no return to the
start) is a closed tour through an extra dummy node of its own last class that costs 0
to reach from anywhere and to leave to the start.

Solvers
- `held-karp`: exact dynamic programming over subsets (Held and Karp, cited in 3.2),
  restricted to class-respecting orders; up to 16 nodes.
- `thesis-ga`: Algorithm 1 as printed (population of path vectors, random groups of
  four, the group's best plus its permutations A, B, C), with the stopping rule (3.35)
  repaired (see `_ga_should_stop`).
- `auto` (the default): `held-karp` up to 12 jobs (exact in about a millisecond; with
  priority classes the ILS alone misses the optimum on a few percent of small
  instances, see tests), `ils` above.
- `ils`: iterated local search, 2-opt, Or-opt and Or-3opt (segment insertion of any
  length) moves and, with one class and a closed tour from
  `tsp_settings.LK3_STEP_MIN_NODES` nodes, a Lin-Kernighan step of up to 12 sequential
  3-opt moves (LKH's basis move), with one class and an open route from
  `tsp_settings.LK_DEEP_MIN_NODES` nodes a Lin-Kernighan move (a chain of up to 10
  2-opt steps), with classes from
  `tsp_kernels.LK3_MIN_NODES` nodes a sequential 3-opt move with reversals
  (Lin-Kernighan depth 2), inside priority segments driven by neighbour
  lists (own class and adjacent classes) with don't-look bits, plus a class-boundary
  move (the end of one segment and the start of the next turned so that the boundary
  edge joins two near nodes of adjacent classes), perturbed by double bridges inside a
  priority segment and, with classes, by forced boundary moves (the local-search
  hybrid the thesis's Moscato reference suggests), the tour cost kept by the moves'
  gains. With one class the bridges are local (three adjacent blocks of up to 200
  nodes, one kick in 16 anywhere) and tours within a tenth of a mean edge of the best
  are accepted (record-to-record travel); with one class and a closed tour from
  LK3_STEP_MIN_NODES nodes the moves scan alpha-nearness candidates
  (the 1-tree after a subgradient ascent, as LKH: `alpha_nearness`) instead of the
  nearest nodes. A closed tour with classes from LK3_STEP_MIN_NODES nodes is solved as a
  tour of one class on penalised costs (a large constant on every edge between
  classes, more between classes that may not follow each other; the clustered TSP's
  transformation, Chisman 1975: `tsp_kernels._ils_penalised`), so that its class
  boundaries are edges like any other for the Lin-Kernighan step.
  Kernels: `gcs.planning.tsp_kernels`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from gcs.kernels import load as _load_kernels
from gcs.planning.solvers import DEFAULT_SOLVER, SOLVERS  # noqa: F401
from gcs.planning.tsp_settings import (LK3_STEP_MIN_NODES, LK_DEEP_MIN_NODES,
                                       WIDE_CANDIDATES_MIN_NODES, WIDE_KICK_SHARE, uses_wide_candidates)

_k = _load_kernels("tsp")  # compiled ahead of time when built (make setup), else numba
HELD_KARP_MAX_NODES = 16
AUTO_EXACT_MAX_JOBS = 12  # Held-Karp: 2^12 12^2 steps, about a millisecond
BIG = 1e300  # stands in for +inf inside numba kernels (blocked edges, thesis 3.2)


@dataclass
class TourResult:
    order: list[int]  # visited job nodes (1..n-1), start and return excluded
    cost: float
    solver: str
    solve_ms: float
    generations: int = 0


# ----------------------------------------------------------------- problem set-up


def _ranks(priorities, n_jobs):
    if priorities is None:
        return np.ones(n_jobs, np.int64)
    pr = np.asarray(priorities)
    levels = np.unique(pr)
    return (np.searchsorted(levels, pr) + 1).astype(np.int64)


def _internal(cost, priorities, closed):
    """Cost matrix and class per node, with the dummy end node for open routes."""
    c = np.asarray(cost, dtype=np.float64)
    n = c.shape[0]
    if c.shape != (n, n) or n < 2:
        raise ValueError("cost must be a square matrix over start + jobs")
    c = np.where(np.isfinite(c), c, BIG)
    cls = np.zeros(n, np.int64)
    cls[1:] = _ranks(priorities, n - 1)
    if not closed:
        cc = np.zeros((n + 1, n + 1))
        cc[:n, :n] = c
        cc[n, :] = 0.0  # dummy -> anything (in particular back to the start) is free
        cc[:, n] = 0.0  # reaching the dummy from the last job is free
        c = cc
        cls = np.append(cls, cls.max() + 1)
    return np.ascontiguousarray(c), cls


def _initial_sorted(cls):
    """Identity order sorted by class (the thesis's organised initial path vector)."""
    return np.argsort(cls, kind="stable").astype(np.int64)


tour_cost = _k.tour_cost

def _result(t, c, cls, closed, solver, ms, generations=0, n_real=None):
    n_real = c.shape[0] - (0 if closed else 1) if n_real is None else n_real
    order = [int(v) for v in t[1:] if v < n_real]
    cost = float(tour_cost(np.asarray(t, np.int64), c))
    return TourResult(order, cost if cost < BIG / 2 else math.inf, solver, ms, generations)


# --------------------------------------------------------------------- Held-Karp


def held_karp(cost, priorities=None, closed=True) -> TourResult:
    """Exact order (Held-Karp dynamic programming), class order respected."""
    c = np.where(np.isfinite(np.asarray(cost, float)), np.asarray(cost, float), BIG)
    n = c.shape[0]
    if n > HELD_KARP_MAX_NODES:
        raise ValueError(f"held-karp handles at most {HELD_KARP_MAX_NODES - 1} jobs, got {n - 1}")
    cls = np.zeros(n, np.int64)
    cls[1:] = _ranks(priorities, n - 1)
    t0 = time.perf_counter()
    if n == 2:
        t, best = np.array([0, 1], np.int64), c[0, 1] + (c[1, 0] if closed else 0.0)
    else:
        t, best = _k.held_karp(np.ascontiguousarray(c), cls, closed)
    ms = (time.perf_counter() - t0) * 1e3
    return TourResult([int(v) for v in t[1:]], float(best) if best < BIG / 2 else math.inf, "held-karp", ms)


# ------------------------------------------------------- thesis GA (Algorithm 1)


def thesis_ga(
    cost, priorities=None, closed=True, seed=0, pop_size=None, max_generations=20000,
    eps_h=0.9, eps_d=0.01, w_min=50,
) -> TourResult:
    """Algorithm 1 with priority segments; population 2N+60 (Figure 3.7), rounded up
    to a multiple of four so that the population splits into groups of four."""
    c, cls = _internal(cost, priorities, closed)
    n_jobs = np.asarray(cost).shape[0] - 1
    p = pop_size or 2 * n_jobs + 60
    p = int(4 * math.ceil(p / 4))
    t0 = time.perf_counter()
    t, _, gens = _k.thesis_ga(c, cls, p, int(max_generations), float(eps_h), float(eps_d), int(w_min), int(seed))
    ms = (time.perf_counter() - t0) * 1e3
    return _result(t, c, cls, closed, "thesis-ga", ms, int(gens))


# ------------------------------------------------- iterated local search (default)


def default_iterations(n_jobs: int, one_class: bool = False, nodes: int | None = None, closed: bool = False) -> int:
    """Kicks of the ILS: 25 per job on small instances (the targets of issue 3), 10 per
    job plus 400 from about 27 jobs on (N = 200 with three classes then stays within
    50 ms: 41-45 ms for 2400 kicks, 17 us each; issue 15, `gcs bench tsp`). With one
    class a kick costs about 11 us (no boundary moves, no segment orientation), so such
    an instance gets 1.5 times the kicks, at most 2400 more; from LK_DEEP_MIN_NODES
    nodes on, where the Lin-Kernighan move makes a kick about 3.7 times as dear, 4/15
    of that: the same time (N = 200: 960 kicks, 40 ms), mean gap to LKH 0.034 -> 0.012 %
    at N = 200 (50 instances), 0.26 -> 0.19 % at N = 1000 (5). From
    STRICT_ACCEPT_MIN_JOBS jobs 3/8: the chain's steps no longer cost a reversal each
    (`tsp_kernels._chain_pos`), which saved 30 % at N = 1000 and little at N = 200;
    N = 1000: 4800 kicks in the time of the 3413 before, mean gap to LKH 0.18 -> 0.16 %
    (17 instances; issue 15). A closed tour from LK3_STEP_MIN_NODES nodes: a ninth of
    `kicks`, for the LK3 step (N = 200: 398 kicks, N = 1000: 1421, about 1.1 times the
    time of the kicks before; N = 200, 80 instances x 2 at equal time, against fast_tsp:
    a tenth +0.0008 %, a ninth -0.0027 %, an eighth -0.0026 %; N = 100: 231 kicks in half
    the time of the 2085 before; `tsp_settings`); WIDE_KICK_SHARE of that where the
    lists are wider (`tsp_settings.uses_wide_candidates`; N = 1000: 1193).
    A closed tour with classes from LK3_STEP_MIN_NODES nodes, solved as one class on
    penalised costs (`uses_penalties`): a quarter of that ninth (N = 200: 99 kicks,
    about 40 ms; `PENALISED_KICKS`).
    `nodes`: the ILS's (jobs, the start and an open route's end; default n_jobs + 1)."""
    base = int(max(200, min(25 * n_jobs, 10 * n_jobs + 400)))
    kicks = min(3 * base // 2, base + 2400)
    nodes = n_jobs + 1 if nodes is None else nodes
    if uses_penalties(one_class, nodes, closed):
        return max(PENALISED_MIN_KICKS, int(kicks // 9 * PENALISED_KICKS))
    if not one_class:
        return base
    if closed and nodes >= LK3_STEP_MIN_NODES:
        return max(200, int(kicks // 9 * WIDE_KICK_SHARE) if uses_wide_candidates(nodes, False) else kicks // 9)
    if nodes < LK_DEEP_MIN_NODES:
        return kicks
    return kicks * 3 // 8 if n_jobs >= STRICT_ACCEPT_MIN_JOBS else max(200, kicks * 4 // 15)


# kicks of a penalised solve (`uses_penalties`) as a share of one class's, and at least;
# three classes, 80 instances x 2 seeds at N = 200, mean gap to LKH-with-penalties:
# 90 kicks 0.025 % (37.5 ms), 120 0.008 % (43.7 ms), 150 0.0001 % (50.2 ms), the
# class-boundary search 0.086 % (47 ms); N = 100 (50 x 2), 100 kicks: 0.004 % in 19.5 ms
# against 0.056 % in 20.2 ms; N = 50: 100 kicks as good as the class search (-0.002 %)
# in the same time, 50 kicks 0.0005 % (issue 15)
PENALISED_KICKS = 0.25
PENALISED_MIN_KICKS = 100


def uses_penalties(one_class: bool, nodes: int, closed: bool) -> bool:
    """Whether the ILS solves the instance as one class on penalised costs
    (`tsp_kernels._ils_penalised`): closed tours with classes from LK3_STEP_MIN_NODES nodes."""
    return closed and not one_class and nodes >= LK3_STEP_MIN_NODES


# share of the kicks that are forced class-boundary moves when there are classes, 30 % of
# them moving a second boundary (tsp_kernels.P_SECOND_BOUNDARY); three classes, N = 200, 50
# instances, mean gap to LKH: 0.2 -> 0.07-0.09 %, 0.35 -> 0.06 %, 0.5 -> 0.05 %, 0.5 with
# the second boundary -> 0.03 % (issue 15, measured interleaved on a loaded machine)
BOUNDARY_KICKS = 0.5
RESTART_AFTER = 1000  # kicks without a new best before the ILS goes back to it (measured: gcs bench tsp)


def ils(cost, priorities=None, closed=True, seed=0, iterations=None, neighbours=10,
        adjacent_neighbours=None, kick_len=None, accept_worse=None, bridge_kicks=None,
        boundary_kicks=None) -> TourResult:
    """Iterated local search (default solver), class order respected. `neighbours`
    nearest of the same class and `adjacent_neighbours` of the adjacent classes per
    node; kicks span at most `kick_len` positions (default: local blocks, see
    `tsp_kernels._draw_bridge`), a share `bridge_kicks` of them
    double bridges (the rest segment swaps and reversals), with classes a share
    `boundary_kicks` of all kicks forced class-boundary moves; `accept_worse` is the
    chance of keeping a tour up to 2 % worse than the best (defaults: `_ils_settings`,
    `BOUNDARY_KICKS`)."""
    c, cls = _internal(cost, priorities, closed)
    n = c.shape[0]
    n_jobs = np.asarray(cost).shape[0] - 1
    one_class = cls[1 : n_jobs + 1].min() == cls[1 : n_jobs + 1].max()  # the jobs' ranks (an open route's dummy is after them)
    iters = default_iterations(n_jobs, one_class, n, closed) if iterations is None else int(iterations)
    penalised = uses_penalties(one_class, n, closed)
    k_adj, kick, worse, p_bridge = _ils_settings(n_jobs, one_class or penalised, adjacent_neighbours, kick_len,
                                                 accept_worse, bridge_kicks)
    t0 = time.perf_counter()
    if n_jobs <= 2 and closed or n_jobs <= 1:
        t = _initial_sorted(cls)
    else:
        fixed_hi = n - 1 if closed else n - 2
        p_bd = BOUNDARY_KICKS if boundary_kicks is None else float(boundary_kicks)
        kernel = _k.ils_penalised if penalised else _k.ils
        t, _ = kernel(c, cls, iters, int(seed), int(neighbours), k_adj, fixed_hi, kick, worse, 0.02, RESTART_AFTER,
                      p_bridge, p_bd)
    ms = (time.perf_counter() - t0) * 1e3
    return _result(t, c, cls, closed, "ils", ms)


# Jobs from which one class accepts no worse tour (accept_worse 0): with the
# Lin-Kernighan move, N = 1000, at equal time, mean gap to LKH 0.19 -> 0.15 % and
# 0.25 -> 0.15 % on two sets of 5 and 6 instances; at N = 200 it did worse (0.012 ->
# 0.037 %, 0.026 -> 0.057 %): there the worse tours escape small funnels (issue 15)
STRICT_ACCEPT_MIN_JOBS = 500


def _ils_settings(n_jobs, one_class, adjacent_neighbours, kick_len, accept_worse, bridge_kicks):
    """Measured defaults (`gcs bench tsp`) for the settings left as None."""
    # measured at N = 200 / 1000 against LKH (issue 15): 8 adjacent-class neighbours
    # beside 10 of the own class, 0.28 % instead of 0.45 % with 5 (three classes, 50
    # instances; 10 nearest of any adjacent-or-own class before: 0.41 %); true
    # double bridges only (segment swaps are undone by Or-3opt), 0.03 % instead of
    # 0.14 % without classes and 0.08 % instead of 0.33 % with three, at equal kicks;
    # bridges limited to 50 or 100 positions were worse at N = 1000 (0.73, 0.33 %)
    k_adj = 8 if adjacent_neighbours is None else int(adjacent_neighbours)
    kick = (1 << 30) if kick_len is None else int(kick_len)
    strict = one_class and n_jobs >= STRICT_ACCEPT_MIN_JOBS
    worse = (0.0 if strict else 0.05) if accept_worse is None else float(accept_worse)
    p_bridge = 1.0 if bridge_kicks is None else float(bridge_kicks)
    return k_adj, kick, worse, p_bridge


def solve(cost, priorities=None, closed=True, solver=DEFAULT_SOLVER, seed=0, **kw) -> TourResult:
    """Order the jobs 1..n-1 of `cost` (node 0 is the start)."""
    if solver == "auto":
        if np.asarray(cost).shape[0] - 1 <= AUTO_EXACT_MAX_JOBS:
            r = held_karp(cost, priorities, closed)
            r.solver = "auto(held-karp)"
            return r
        r = ils(cost, priorities, closed, seed=seed, **kw)
        r.solver = "auto(ils)"
        return r
    if solver == "ils":
        return ils(cost, priorities, closed, seed=seed, **kw)
    if solver == "thesis-ga":
        return thesis_ga(cost, priorities, closed, seed=seed, **kw)
    if solver == "held-karp":
        return held_karp(cost, priorities, closed)
    raise ValueError(f"unknown solver {solver!r} (choose from {', '.join(SOLVERS)})")


def warm_up(solver: str | None = None) -> None:
    """Load the compiled kernels (numba cache) so that timings measure the solve;
    only those of `solver` when given."""
    c = euclidean_cost(np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [0.5, 2]]))
    if solver in (None, "ils", "auto"):
        ils(c, [1, 1, 2, 2], closed=False, iterations=5)
    if solver in (None, "thesis-ga"):
        thesis_ga(c, max_generations=3)
    if solver in (None, "held-karp", "auto"):
        held_karp(c, [1, 2, 2, 2])


def euclidean_cost(points) -> np.ndarray:
    """(3.31) generalised to any dimension: c_ij = ||p_i - p_j||_2."""
    p = np.asarray(points, float)
    return np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(-1))


def is_class_ordered(order, priorities_by_node) -> bool:
    pr = [priorities_by_node[v] for v in order]
    return all(a <= b for a, b in zip(pr, pr[1:]))
