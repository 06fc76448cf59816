"""Fleet allocation (gcs.planning.allocation, issue 14): every job by exactly one
vehicle, class order per vehicle, jobs bound to a vehicle stay there, the route cap
holds, the min-max objective against brute force on small instances, determinism."""

import itertools

import numpy as np
import pytest

from gcs.planning import allocation as al
from gcs.planning import tsp


def _instance(n_jobs, V, seed, classes=1, cap=np.inf, closed=True, dwell=0.0, fixed=None):
    rng = np.random.default_rng(seed)
    pts = np.vstack([rng.uniform(0, 10, (V, 2)), rng.uniform(0, 10, (n_jobs, 2))])
    n = len(pts)
    prio = np.r_[np.zeros(V, np.int64), rng.integers(1, classes + 1, n_jobs)]
    fx = np.full(n, -1, np.int64)
    for node, k in (fixed or {}).items():
        fx[node] = k
    return al.Instance(tsp.euclidean_cost(pts), np.r_[np.zeros(V), np.full(n_jobs, dwell)], prio, fx, cap, closed)


def _route_time(inst, k, route):
    e = [k, *route] + ([k] if inst.closed else [])
    return sum(inst.travel[a, b] + (inst.dwell[b] if b >= 0 else 0) for a, b in zip(e, e[1:]))


@pytest.mark.parametrize("n_jobs,V,classes", [(12, 2, 1), (40, 3, 2), (60, 5, 3)])
def test_every_job_once_in_class_order(n_jobs, V, classes):
    inst = _instance(n_jobs, V, 3, classes=classes, dwell=0.3)
    a = al.allocate(inst, V, seed=1)
    flown = sorted(u for r in a.routes for u in r)
    assert flown == list(range(V, V + n_jobs))
    for r in a.routes:
        pr = [inst.priority[u] for u in r]
        assert pr == sorted(pr)
    for k, r in enumerate(a.routes):
        assert a.finish_s[k] == pytest.approx(_route_time(inst, k, r))
    assert a.makespan_s == pytest.approx(max(a.finish_s))
    # the class-1 completion is reported from the routes
    done1 = []
    for k, r in enumerate(a.routes):
        c1 = [u for u in r if inst.priority[u] == 1]
        if c1:
            done1.append(_route_time(al.Instance(inst.travel, inst.dwell, inst.priority, inst.fixed, closed=False),
                                     k, c1))
    assert a.class_done_s[1] == pytest.approx(max(done1))


def test_bound_jobs_stay_on_their_vehicle():
    V = 3
    inst = _instance(30, V, 5, fixed={V + 0: 2, V + 1: 2, V + 7: 0})
    a = al.allocate(inst, V, seed=0)
    assert V + 0 in a.routes[2] and V + 1 in a.routes[2] and V + 7 in a.routes[0]


def test_route_cap_holds_or_is_refused():
    V = 3
    free = al.allocate(_instance(40, V, 9), V)
    cap = free.makespan_s * 1.05
    capped = al.allocate(_instance(40, V, 9, cap=cap), V, objective="total")
    assert max(capped.finish_s) <= cap + 1e-6
    assert capped.total_length_m <= free.total_length_m + 1e-6  # the total objective is no worse
    with pytest.raises(al.InfeasibleError):
        al.allocate(_instance(40, V, 9, cap=free.makespan_s * 0.3), V)


def _brute_force_makespan(inst, V):
    jobs = list(range(V, inst.n))
    best = np.inf
    for assign in itertools.product(range(V), repeat=len(jobs)):
        worst = 0.0
        for k in range(V):
            mine = [u for u, a in zip(jobs, assign) if a == k]
            if mine:
                nodes = [k, *mine]
                worst = max(worst, tsp.held_karp(inst.travel[np.ix_(nodes, nodes)], closed=True).cost)
        best = min(best, worst)
    return best


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_min_max_optimal_on_small_instances(seed):
    inst = _instance(7, 2, 100 + seed)
    a = al.allocate(inst, 2, objective="makespan", seed=0)
    assert a.makespan_s <= _brute_force_makespan(inst, 2) * (1 + 1e-9)


def test_more_vehicles_shorter_makespan_and_deterministic():
    one = al.allocate(_instance(50, 1, 4), 1)
    inst = _instance(50, 1, 4)
    three = al.Instance(np.pad(inst.travel, ((2, 0), (2, 0)), mode="edge"), np.r_[0, 0, inst.dwell],
                        np.r_[0, 0, inst.priority], np.r_[-1, -1, inst.fixed], np.inf, True)
    a = al.allocate(three, 3, seed=7)
    b = al.allocate(three, 3, seed=7)
    assert a.routes == b.routes
    assert a.makespan_s < 0.6 * one.makespan_s  # a third of the tour plus the way out and back


@pytest.mark.parametrize("objective", ["makespan", "total", "minmax"])
def test_annealing_improves_on_the_local_search_alone(objective):
    """The ruin-and-recreate annealing (rounds > 0) ends no worse than construction plus
    local search (rounds = 0), and strictly better on the objective it is run for."""
    V = 3
    inst = _instance(80, V, 21, dwell=0.2)
    plain = al.allocate(inst, V, objective=objective, seed=3, rounds=0)
    annealed = al.allocate(inst, V, objective=objective, seed=3)
    key = {"makespan": lambda a: (a.makespan_s, a.total_travel_s),
           "total": lambda a: (a.total_travel_s,),
           "minmax": lambda a: (a.class_done_s[1], a.makespan_s)}[objective]
    assert key(annealed) < key(plain)
    assert sorted(u for r in annealed.routes for u in r) == list(range(V, V + 80))
    again = al.allocate(inst, V, objective=objective, seed=3)
    assert again.routes == annealed.routes  # the rounds are counted, not timed


def test_annealing_keeps_bound_jobs_classes_and_the_cap():
    """Open routes, three classes, bound jobs and a cap near the min-max optimum: the
    annealing moves only free jobs, within the class order and the cap."""
    V = 4
    bound = {V + 2: 1, V + 5: 3, V + 11: 0}
    free = al.allocate(_instance(60, V, 8, classes=3, closed=False, fixed=bound), V, seed=2)
    cap = free.makespan_s * 1.1
    inst = _instance(60, V, 8, classes=3, cap=cap, closed=False, fixed=bound)
    a = al.allocate(inst, V, objective="total", seed=2)
    assert max(a.finish_s) <= cap + 1e-6
    for node, k in bound.items():
        assert node in a.routes[k]
    for r in a.routes:
        pr = [inst.priority[u] for u in r]
        assert pr == sorted(pr)
    for k, r in enumerate(a.routes):
        assert a.finish_s[k] == pytest.approx(_route_time(inst, k, r))


def test_soft_max_annealing_still_allocates(monkeypatch):
    """The optional soft max (a 2^k-norm of the route times in the annealing) keeps the
    allocation valid and no worse than local search alone."""
    V = 3
    inst = _instance(40, V, 12)
    plain = al.allocate(inst, V, objective="makespan", seed=1, rounds=0)
    monkeypatch.setattr(al, "SOFT_MAX", 3)
    soft = al.allocate(inst, V, objective="makespan", seed=1)
    assert sorted(u for r in soft.routes for u in r) == list(range(V, V + 40))
    assert soft.makespan_s <= plain.makespan_s + 1e-9
    for k, r in enumerate(soft.routes):
        assert soft.finish_s[k] == pytest.approx(_route_time(inst, k, r))
