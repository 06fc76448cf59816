"""Allocation of a mission's jobs to a fleet (issue 14): every job flown by exactly one
vehicle, each vehicle flying its jobs in priority-class order (thesis 3.2's class order,
per vehicle), the objective in order:

  1. the time the last class-1 job is done (over all vehicles), then class 2, ...,
  2. the makespan (the last vehicle back home, or at its last job without return_home),
  3. the total length.

Lexicographic, so the classes are solved one after the other (a *stage* per class):
stage c starts each vehicle where and when it finished class c - 1 and minimises the
time its last class-c job is done, then the makespan estimate (the return home after
it), then the total time. Each stage is a min-max vehicle-routing problem with
per-vehicle start points, ready times, end points (home, or free without return_home)
and a route cap (the endurance less the landing reserve, `vehicle.endurance_s`):

  construction  cheapest insertion (jobs bound to a vehicle first, then the farthest
                from any start), within the cap
  annealing     ruin and recreate (SISR-like, compiled: gcs.planning.allocation_kernels):
                remove strings of consecutive jobs from the routes of the jobs nearest a
                random one, re-insert them one by one where the objective grows least,
                accept by a cooling threshold on the lexicographic key folded into one
                number; a fixed, seeded number of rounds (not a clock), so deterministic
  local search  relocate, swap and tail exchange (2-opt*) from the critical routes to
                the others, then 2-opt and Or-opt inside every route, until nothing
                improves
  polish        each route re-ordered by the single-vehicle TSP with its start and end
                (gcs.planning.tsp.solve: (3.31)-(3.35), exact up to 12 jobs), kept when
                shorter

Times: travel = route length (obstacle-avoiding, gcs.planning.routes) / speed, plus the
dwell at each job. The speed is calibrated against the planned trajectories by
gcs.planning.fleet_plan. The same solver, with `objective="total"`, minimises the total
length under the route cap, and with `objective="makespan"` the longest flight alone
(both for the comparison with pyvrp in `gcs bench allocation`, where one class and
return home make "minmax" put the last job before the return).
Deterministic: the same instance and seed give the same allocation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from gcs.planning import allocation_kernels as K
from gcs.planning import tsp

EPS = 1e-9
OBJECTIVES = ("minmax", "total", "makespan")


@dataclass
class Instance:
    """Nodes 0..V-1: the vehicles' take-off points; V..n-1: the jobs."""
    travel: np.ndarray  # (n, n) s
    dwell: np.ndarray  # (n,) s, 0 at the take-off points
    priority: np.ndarray  # (n,) class per node (ignored at the take-off points)
    fixed: np.ndarray  # (n,) the vehicle a job must be flown by, -1: any
    cap: float = np.inf  # s per vehicle, from take-off to home (or to the last job)
    closed: bool = True  # return home
    length: np.ndarray | None = None  # (n, n) m, for the reported total length

    def __post_init__(self):
        self.n = self.travel.shape[0]


class InfeasibleError(ValueError):
    """No allocation keeps every vehicle within the cap."""


@dataclass
class Allocation:
    routes: list  # per vehicle, job nodes in flying order
    finish_s: list  # per vehicle: estimated end of its flight (back home when closed)
    class_done_s: dict  # class -> when its last job is done
    makespan_s: float
    total_travel_s: float
    total_length_m: float
    solve_ms: float
    stats: dict = field(default_factory=dict)


def _route_time(A, start, route, end, ready=0.0) -> tuple[float, float]:
    e = [start, *route, end]
    final = ready + float(A[e[:-1], e[1:]].sum())
    return (final - float(A[e[-2], e[-1]]) if route else float("nan")), final


def _polish(A, travel, start, route, end, ready):
    """The route re-ordered by the single-vehicle TSP from its start to its end (an end
    other than the start is a last class of its own), kept when it is shorter."""
    if len(route) < 3:
        return route
    virtual = end >= len(travel)
    tail = [] if virtual or end == start else [end]
    nodes = [start, *route, *tail]
    res = tsp.solve(travel[np.ix_(nodes, nodes)], [1] * len(route) + [2] * len(tail), closed=(end == start),
                    solver="auto", seed=0)
    new = [nodes[v] for v in res.order if 1 <= v <= len(route)]
    old_t = _route_time(A, start, route, end, ready)
    new_t = _route_time(A, start, new, end, ready)
    return new if (new_t[1], new_t[0]) < (old_t[1] - EPS, old_t[0]) else route


def _anneal(A, R, L, st, en, rd, cap, fixed, jobs, objective, rounds, seed):
    """The ruin-and-recreate annealing (K.ruin_recreate) with its temperatures scaled by
    the mean route time of the current solution; the number of accepted rounds. Two
    chains from the same start, the better kept (measured: either alone loses a few per
    cent on some instances): under a finite cap, one keeps every route within it and one
    may cross it at a price (CAP_PENALTY); without, two weights of the next key (FOLDS)."""
    if len(jobs) < 3 or rounds <= 0:
        return 0
    V = len(L)
    nb = K.neighbours(A, np.asarray(jobs, np.int64), min(NEIGHBOURS, len(jobs) - 1))
    scale = max(EPS, sum(_route_time(A, st[k], list(R[k, :L[k]]), en[k], rd[k])[1] - rd[k] for k in range(V)) / V)
    ruin_max, string_max = (TOTAL_RUIN_MAX, TOTAL_STRING_MAX) if objective == 1 else (RUIN_MAX, STRING_MAX)
    q = max(2, min(ruin_max, len(jobs) // 4))
    t_start, t_end = TEMPERATURES[objective]
    chains = []
    settings = [(0.0, FOLD_WEIGHT), (CAP_PENALTY, FOLD_WEIGHT)] if np.isfinite(cap) else [(0.0, w) for w in FOLDS]
    for pen, fold in settings:
        Rc, Lc = R.copy(), L.copy()
        kept = K.ruin_recreate(A, Rc, Lc, st, en, rd, cap, pen, fixed, objective, nb, GRANULAR, rounds, q, string_max,
                               fold, SOFT_MAX, t_start * scale, t_end * scale, seed)
        chains.append((tuple(K._stage_key(A, Rc, Lc, st, en, rd, objective)), len(chains), Rc, Lc, kept))
    _, _, Rb, Lb, kept = min(chains, key=lambda c: c[:2])
    R[:], L[:] = Rb, Lb
    return kept


def _stage(A, D, travel, starts, ready, ends, cap, fixed, jobs, objective, rounds, seed):
    """One class: routes of `jobs` per vehicle (lists), or InfeasibleError(job)."""
    V = len(starts)
    R = np.full((V, max(1, len(jobs))), -1, np.int64)
    L = np.zeros(V, np.int64)
    st, en, rd = np.asarray(starts, np.int64), np.asarray(ends, np.int64), np.asarray(ready, float)
    to_start = travel[np.ix_(starts, jobs)].min(axis=0)
    order = sorted(range(len(jobs)), key=lambda i: (fixed[jobs[i]] < 0, -to_start[i], jobs[i]))
    # constructed for the min-max (balanced routes fit a cap best), whatever the objective
    seq = np.array([jobs[i] for i in order], np.int64)
    bad = K.insert_all(A, R, L, st, en, rd, cap, fixed, 0, seq)
    if bad >= 0 and objective == 1:  # greedy missed the cap: the min-max solution, if within it
        R[:], L[:] = -1, 0
        K.insert_all(A, R, L, st, en, rd, np.inf, fixed, 0, seq)
        K.local_search(A, D, R, L, st, en, rd, np.inf, fixed, 0, 100_000)
        _anneal(A, R, L, st, en, rd, np.inf, fixed, jobs, 0, rounds, seed)
        longest = max(_route_time(A, starts[k], list(R[k, :L[k]]), ends[k], ready[k])[1] for k in range(V))
        bad = -1 if longest <= cap + EPS else bad
    if bad >= 0:
        raise InfeasibleError(int(bad))
    if objective == 1:  # from a balanced start, which keeps the annealing within the cap
        K.local_search(A, D, R, L, st, en, rd, cap, fixed, 0, 100_000)
    kept = _anneal(A, R, L, st, en, rd, cap, fixed, jobs, objective, rounds, seed)
    K.local_search(A, D, R, L, st, en, rd, cap, fixed, objective, 100_000)
    routes = [[int(u) for u in R[k, : L[k]]] for k in range(V)]
    routes = [_polish(A, travel, starts[k], routes[k], ends[k], ready[k]) for k in range(V)]
    return routes, kept


NEIGHBOURS = 30  # jobs near a ruin's pivot whose routes lose a string
GRANULAR = 30  # the recreate tries the gaps next to this many nearest jobs (0: every gap)
CAP_PENALTY = 0.5  # the second chain's price of a second over the cap
RUIN_MAX = 12  # jobs out per ruin, at most
STRING_MAX = 6  # consecutive jobs out of one route, at most
# the total objective under a cap gains from emptying whole routes: larger ruins (measured)
TOTAL_RUIN_MAX, TOTAL_STRING_MAX = 24, 12
FOLD_WEIGHT = 0.1  # weight of the next key in the annealing's folded objective
FOLDS = (0.1, 0.03)  # the weights of the two chains without a cap
SOFT_MAX = 0  # the annealing's longest route: a (2^SOFT_MAX)-norm of the routes' times; 0: the max
# annealing temperatures (start, end), fractions of the mean route time, per objective
# (minmax, total, makespan): the total has more even moves to cross, so a warmer search
TEMPERATURES = ((0.01, 0.0002), (0.03, 0.003), (0.01, 0.0002))
TOTAL_ROUNDS = 0.5  # the total objective's share of the rounds (measured: as good with half)


def default_rounds(n_jobs: int) -> int:
    """Ruin-and-recreate rounds per class (what `gcs bench allocation` measures)."""
    return int(min(20_000, 100 * n_jobs))


def allocate(inst: Instance, n_vehicles: int, objective: str = "minmax", seed: int = 0,
             rounds: int | None = None) -> Allocation:
    """Allocate the job nodes n_vehicles..n-1 of `inst`; InfeasibleError (the job node)
    when no vehicle can take a job within the cap."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}")
    t0 = time.perf_counter()
    V, n = n_vehicles, inst.n
    travel = np.ascontiguousarray(inst.travel, float)
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = travel + inst.dwell[None, :n]  # an edge's time includes the dwell at its end
    D = np.r_[np.asarray(inst.dwell, float), 0.0]
    fixed = np.r_[np.asarray(inst.fixed, np.int64), -1]
    ends = list(range(V)) if inst.closed else [n] * V  # node n: the free end of an open route
    obj = OBJECTIVES.index(objective)
    jobs = np.arange(V, n)
    starts, ready = list(range(V)), np.zeros(V)
    routes = [[] for _ in range(V)]
    class_done, kept = {}, 0
    for c in sorted(set(int(p) for p in inst.priority[jobs])):
        cj = [int(u) for u in jobs if inst.priority[u] == c]
        r = default_rounds(len(cj)) if rounds is None else rounds
        r = int(r * TOTAL_ROUNDS) if rounds is None and objective == "total" else r
        part, kc = _stage(A, D, travel, starts, ready, ends, float(inst.cap), fixed, cj, obj, r, seed + c)
        kept += kc
        done = []
        for k in range(V):
            if part[k]:
                d, _ = _route_time(A, starts[k], part[k], ends[k], ready[k])
                routes[k] += part[k]
                starts[k], ready[k] = part[k][-1], d
                done.append(d)
        class_done[c] = max(done)
    final = [_route_time(A, k, routes[k], ends[k])[1] for k in range(V)]
    length = inst.length if inst.length is not None else travel
    total_len = total_travel = 0.0
    for k in range(V):
        e = [k, *routes[k]] + ([k] if inst.closed else [])
        total_len += float(length[e[:-1], e[1:]].sum())
        total_travel += float(travel[e[:-1], e[1:]].sum())
    return Allocation(routes, final, class_done, float(max(final)), total_travel, total_len,
                      (time.perf_counter() - t0) * 1e3, {"ruin_recreate_kept": kept})
