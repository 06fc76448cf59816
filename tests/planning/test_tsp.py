"""Job ordering solvers (thesis 3.2): exactness, priorities, fixed start, open routes,
blocked edges and the repaired GA stopping rule (3.35). Seeded random instances."""

import itertools
import math

import numpy as np
import pytest

from gcs.planning import tsp
from gcs.planning import tsp_kernels as tk


def brute_force(c, prio, closed):
    n = len(c)
    best = math.inf
    for perm in itertools.permutations(range(1, n)):
        if prio is not None and any(prio[a - 1] > prio[b - 1] for a, b in zip(perm, perm[1:])):
            continue
        t = (0,) + perm
        cost = sum(c[t[i], t[i + 1]] for i in range(n - 1)) + (c[t[-1], 0] if closed else 0)
        best = min(best, cost)
    return best


def route_cost(c, order, closed):
    t = [0] + list(order)
    return sum(c[a, b] for a, b in zip(t, t[1:])) + (c[t[-1], 0] if closed else 0.0)


@pytest.mark.parametrize("closed", [True, False])
@pytest.mark.parametrize("with_prio", [False, True])
def test_held_karp_matches_brute_force(closed, with_prio):
    rng = np.random.default_rng(3)
    for _ in range(4):
        p = rng.uniform(0, 10, (8, 3))  # 3D distances
        c = tsp.euclidean_cost(p)
        prio = list(rng.integers(1, 4, 7)) if with_prio else None
        r = tsp.held_karp(c, prio, closed)
        assert r.cost == pytest.approx(brute_force(c, prio, closed), rel=1e-12)
        assert r.cost == pytest.approx(route_cost(c, r.order, closed), rel=1e-12)
        assert sorted(r.order) == list(range(1, 8))
        if prio:
            assert tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, 8)})


@pytest.mark.parametrize("solver", ["ils", "thesis-ga"])
def test_heuristics_optimal_on_small_instances(solver):
    rng = np.random.default_rng(11)
    hits = 0
    for k in range(10):
        c = tsp.euclidean_cost(rng.uniform(1, 100, (10, 2)))
        r = tsp.solve(c, solver=solver, seed=k)
        assert r.cost == pytest.approx(route_cost(c, r.order, True))
        hits += r.cost <= tsp.held_karp(c).cost * (1 + 1e-9)
    assert hits == 10


@pytest.mark.parametrize("closed", [True, False])
def test_ils_priorities_and_open_routes_near_exact(closed):
    # the ILS alone: class order always, optimum on most small instances (this is why
    # the default `auto` uses Held-Karp up to 12 jobs), never far off
    hits = 0
    for k in range(30):
        rng = np.random.default_rng(k)
        c = tsp.euclidean_cost(rng.uniform(0, 10, (13, 3)))
        prio = list(rng.integers(1, 4, 12))
        r = tsp.ils(c, prio, closed, seed=k)
        assert tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, 13)})
        exact = tsp.held_karp(c, prio, closed).cost
        assert r.cost <= exact * 1.05
        hits += r.cost <= exact * (1 + 1e-9)
        d = tsp.solve(c, prio, closed)  # default: exact here
        assert d.cost == pytest.approx(exact, rel=1e-12) and d.solver == "auto(held-karp)"
    assert hits >= 29  # 30 of 30 measured with the boundary moves (27 of 30 open routes before)


def test_segment_orientation_dp_flips_segments():
    # three classes laid out so that the best tour runs every class backwards
    # compared with the nearest-neighbour start: the orientation DP must find it
    rng = np.random.default_rng(8)
    for _ in range(5):
        c = tsp.euclidean_cost(rng.uniform(0, 100, (40, 2)))
        prio = list(rng.integers(1, 4, 39))
        r = tsp.ils(c, prio)
        cc, cls = tsp._internal(c, prio, True)
        t = np.array([0] + r.order, np.int64)
        pos = _positions(t)
        lo, hi = tk._seg_bounds(cls, t)
        starts = [p for p in range(1, len(t)) if lo[p] == p and hi[p] > lo[p]]
        slo, shi = np.array(starts, np.int64), np.array([hi[p] for p in starts], np.int64)
        dp = np.empty((len(starts), 2)), np.empty((len(starts), 2), np.int64)  # the DP's scratch
        # the result is orientation-optimal: reversing any segment does not help
        assert not tk._orient_segments(t.copy(), pos.copy(), cc, slo, shi, len(starts), *dp)
        before = tsp.tour_cost(t, cc)
        for k in range(len(starts)):  # turn every segment round: the DP restores the cost
            tk._reverse(t, pos, slo[k], shi[k])
        assert tk._orient_segments(t, pos, cc, slo, shi, len(starts), *dp) or tsp.tour_cost(t, cc) == pytest.approx(before)
        assert tsp.tour_cost(t, cc) <= before + 1e-9


def test_ils_near_lkh_style_quality_on_200():
    # against a long multi-seed run of itself is circular; use Held-Karp-free bound:
    # the ILS tour must beat plain nearest neighbour + local search clearly and be
    # class ordered with three classes
    rng = np.random.default_rng(2)
    c = tsp.euclidean_cost(rng.uniform(1, 100, (200, 2)))
    prio = list(rng.integers(1, 4, 199))
    r0 = tsp.ils(c, prio, iterations=0)
    r = tsp.ils(c, prio)
    assert tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, 200)})
    assert r.cost < r0.cost * 0.985  # the penalised search's first local optimum is 2.5 % above its result
    assert sorted(r.order) == list(range(1, 200))


def test_penalised_costs_order_the_classes():
    # the argument of tsp_kernels._ils_penalised, by enumeration of every tour: on the
    # penalised costs a class-ordered tour (either way round) costs its own cost plus
    # (K + 1) m, any other at least (K + 2) m
    rng = np.random.default_rng(5)
    for n_classes in (1, 2, 3, 4):
        c = tsp.euclidean_cost(rng.uniform(0, 10, (8, 2)))
        cc, cls = tsp._internal(c, list(rng.integers(1, n_classes + 1, 7)), True)
        k, m = int(cls.max()), 2.0 * tsp.tour_cost(tk._nearest_neighbour_start(cc, cls), cc)
        cp = tk._penalised_costs(cc, cls, m)
        for perm in itertools.permutations(range(1, 8)):
            t = np.array((0,) + perm, np.int64)
            d = np.diff(cls[t[1:]])
            if np.all(d >= 0) or np.all(d <= 0):
                assert tsp.tour_cost(t, cp) == pytest.approx(tsp.tour_cost(t, cc) + (k + 1) * m)
            else:
                assert tsp.tour_cost(t, cp) >= (k + 2) * m


def test_penalised_ils_exact_on_small_instances():
    # the penalised search alone (`ils` takes it from LK3_STEP_MIN_NODES nodes) against
    # Held-Karp: class order always, the optimum on every instance
    for k in range(20):
        rng = np.random.default_rng(100 + k)
        c = tsp.euclidean_cost(rng.uniform(0, 10, (14, 2)))
        prio = list(rng.integers(1, 4, 13))
        cc, cls = tsp._internal(c, prio, True)
        t, cost = tk._ils_penalised(cc, cls, 300, k, 10, 8, 13, 1 << 30, 0.05, 0.02, 1000, 1.0, 0.5)
        assert t[0] == 0 and sorted(t) == list(range(14)) and np.all(np.diff(cls[t]) >= 0)
        assert cost == pytest.approx(tsp.tour_cost(t, cc), rel=1e-12)
        assert cost == pytest.approx(tsp.held_karp(c, prio).cost, rel=1e-9)


@pytest.mark.parametrize("n_classes", [2, 3, 6])
def test_ils_with_classes_uses_penalties_and_keeps_class_order(n_classes):
    for k in range(3):
        rng = np.random.default_rng(k)
        c = tsp.euclidean_cost(rng.uniform(1, 100, (90, 2)))
        prio = list(rng.integers(1, n_classes + 1, 89))
        prio[5] = n_classes + 1  # a class of one job
        assert tsp.uses_penalties(False, 90, True)
        r = tsp.ils(c, prio, seed=k)
        assert sorted(r.order) == list(range(1, 90))
        assert tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, 90)})
        assert r.cost == pytest.approx(route_cost(c, r.order, True))


def test_penalised_ils_falls_back_when_the_first_tour_is_blocked():
    # every return to the start is blocked but one, from a job the nearest-neighbour
    # tour does not end at: the penalties would be infinite, the class moves still
    # find the one finite tour (and end: before tsp_kernels.LS_MOVES_PER_NODE this
    # search never did, the rounding of costs near tsp.BIG let its moves cycle)
    rng = np.random.default_rng(4)
    c = tsp.euclidean_cost(rng.uniform(1, 100, (60, 2)))
    prio = [1] * 30 + [2] * 29
    cc, cls = tsp._internal(c, prio, True)
    last = tk._nearest_neighbour_start(cc, cls)[-1]
    allowed = next(v for v in range(31, 60) if v != last)
    c[31:60, 0] = math.inf
    c[allowed, 0] = c[0, allowed]
    r = tsp.ils(c, prio, seed=1)
    assert math.isfinite(r.cost) and r.order[-1] == allowed
    assert tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, 60)})


def test_blocked_edges_infinite_cost():
    # square 0-1-2-3; the diagonal and the edge 1-2 are blocked: the GA must avoid 1-2
    p = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [2, 0.5]], float)
    c = tsp.euclidean_cost(p)
    c[1, 2] = c[2, 1] = np.inf
    for solver in tsp.SOLVERS:
        r = tsp.solve(c, solver=solver)
        assert r.solver.startswith(solver)
        assert math.isfinite(r.cost)
        t = [0] + r.order + [0]
        assert {(1, 2), (2, 1)}.isdisjoint(zip(t, t[1:]))
    c[1, :] = np.inf
    c[:, 1] = np.inf
    np.fill_diagonal(c, 0)
    assert math.isinf(tsp.thesis_ga(c).cost)


def test_printed_stopping_rule_stops_at_once_repaired_rule_runs():
    # (3.35) as printed: iprev = floor(0.9 * 0) = 0, 1 - J/J = 0 < 0.1 -> stop at i = 0
    hist = np.array([100.0, 90.0, 80.0])
    i, eps_h, eps_d = 0, 0.9, 0.1
    ip = math.floor(eps_h * i)
    assert 1 - hist[i] / hist[ip] < eps_d  # the printed rule: stops before generation 1
    # the repaired rule waits for a window of w_min generations
    assert not tk._ga_should_stop(hist, 0, 0.9, 0.1, 50)
    long = np.linspace(1000, 500, 1000)
    assert not tk._ga_should_stop(long, 499, 0.9, 0.01, 50)  # still improving
    flat = np.r_[np.linspace(1000, 500, 400), np.full(600, 500.0)]
    assert tk._ga_should_stop(flat, 600, 0.9, 0.01, 50)
    rng = np.random.default_rng(1)
    c = tsp.euclidean_cost(rng.uniform(1, 100, (20, 2)))
    r = tsp.thesis_ga(c)
    assert r.generations >= 50 / 0.1 - 10  # ran past the window, not stopped at once
    assert r.cost <= tsp.ils(c).cost * 1.15


def test_ga_population_groups_of_four_and_seeded():
    rng = np.random.default_rng(9)
    c = tsp.euclidean_cost(rng.uniform(1, 100, (7, 2)))  # 2N+60 = 72: a multiple of 4
    a, b = tsp.thesis_ga(c, seed=4), tsp.thesis_ga(c, seed=4)
    assert a.order == b.order
    r = tsp.thesis_ga(c, pop_size=2 * 6 + 61)  # rounded up, still runs
    assert sorted(r.order) == list(range(1, 7))


def test_double_bridge_is_a_four_change_and_its_cost_change_is_exact():
    # B C D -> D C B inside a priority segment; the ILS keeps the tour cost by the
    # kick's change minus the moves' gains, so the change must match tour_cost
    rng = np.random.default_rng(5)
    c = tsp.euclidean_cost(rng.uniform(0, 100, (30, 2)))
    cls = np.r_[0, np.ones(29, np.int64)].astype(np.int64)
    t = np.arange(30, dtype=np.int64)
    pos = t.copy()
    lo, hi, cand, slo, shi = tk._movable_segments(cls, t, 29)
    queue, inq, ht = np.empty(30, np.int64), np.zeros(30, np.bool_), np.zeros(4, np.int64)
    four = 0
    for seed in range(20):
        np.random.seed(seed)  # numba kernels draw from numpy's legacy generator
        before = tsp.tour_cost(t, c)
        old = t.copy()
        kicked, delta, known = tk._kick(t, pos, c, lo, hi, cand, slo, shi, 1 << 30, False, 1.0, queue, inq, ht)
        if not kicked:
            continue
        assert known and tsp.tour_cost(t, c) - before == pytest.approx(delta, abs=1e-9)
        assert sorted(t) == list(range(30)) and t[0] == 0 and np.array_equal(pos[t], np.arange(30))
        edges = lambda u: {tuple(sorted(e)) for e in zip(u, np.roll(u, -1))}  # noqa: E731
        four += len(edges(old) - edges(t)) == 4  # a double bridge, not a (3-change) segment swap
    assert four >= 15
    x, y, w, z = 3, 6, 10, 15
    t0 = np.arange(30, dtype=np.int64)
    t1, p1 = t0.copy(), t0.copy()
    tk._double_bridge4(t1, p1, x, y, w, z, queue, inq, ht)
    assert list(t1) == list(t0[:x]) + list(t0[w:z]) + list(t0[y:w]) + list(t0[x:y]) + list(t0[z:])


def test_neighbour_lists_hold_own_and_adjacent_classes():
    rng = np.random.default_rng(6)
    c = tsp.euclidean_cost(rng.uniform(0, 100, (60, 2)))
    cc, cls = tsp._internal(c, list(rng.integers(1, 4, 59)), True)
    nb = tk._neighbours(cc, cls, 6, 3)
    for a in range(1, 60):
        row = [b for b in nb[a] if b >= 0]
        assert sum(cls[b] == cls[a] for b in row) == 6  # every class has > 6 members here
        assert all(abs(cls[b] - cls[a]) <= 1 or {cls[a], cls[b]} == {0, 3} for b in row)
        assert all(cc[a, x] <= cc[a, y] for x, y in zip(row, row[1:]))  # sorted: the moves stop early


def test_boundary_move_gain_is_exact_and_keeps_class_order():
    # the boundary move turns the end of class k's segment and the start of k + 1's
    # so that the boundary edge becomes (u, v): its gain must be the cost change,
    # the class order kept, and the kick version must reach every boundary
    rng = np.random.default_rng(12)
    c = tsp.euclidean_cost(rng.uniform(0, 100, (40, 2)))
    cc, cls = tsp._internal(c, list(rng.integers(1, 4, 39)), True)
    t = tsp._initial_sorted(cls)
    pos = _positions(t)
    seg_end = tk._seg_bounds(cls, t)[1]
    queue, inq, ht = np.empty(40, np.int64), np.zeros(40, np.bool_), np.array([0, 0, 40, -1], np.int64)
    moved = set()
    for u in range(40):
        for v in range(40):
            i, b, j = tk._boundary_cuts(u, v, pos, cls, seg_end, 39)
            if i < 0:  # not of adjacent classes, or (u, v) is the boundary edge already
                assert abs(cls[u] - cls[v]) != 1 or abs(int(pos[u]) - int(pos[v])) == 1
                continue
            before = tsp.tour_cost(t, cc)
            gain = tk._boundary_gain(t, cc, i, b, j)
            tk._boundary_apply(t, pos, i, b, j, queue, inq, ht)
            assert before - tsp.tour_cost(t, cc) == pytest.approx(gain, abs=1e-9)
            assert np.array_equal(cls[t], np.sort(cls[t])) and np.array_equal(pos[t], np.arange(40))
            lo_cls, hi_cls = sorted((u, v), key=lambda x: cls[x])
            assert pos[hi_cls] == pos[lo_cls] + 1 and cls[hi_cls] == cls[lo_cls] + 1  # the new boundary edge
            moved.add(int(cls[lo_cls]))
    assert moved == {0, 1, 2}  # start -> class 1, 1 -> 2, 2 -> 3
    assert ht[2] >= 1 and ht[3] <= 39  # the touched range never covers the fixed start


def _shuffled_in_classes(rng, cls):
    """A random class-sorted tour starting at node 0, and its inverse."""
    t = tsp._initial_sorted(cls)
    for k in np.unique(cls[t])[1:]:
        idx = np.nonzero(cls[t] == k)[0]
        t[idx] = rng.permutation(t[idx])
    return t, _positions(t)


def _positions(t):
    """The inverse of the tour t: pos[t[i]] = i."""
    pos = np.empty_like(t)
    pos[t] = np.arange(t.size)
    return pos


def _move_instance(rng, n_points, classes, closed):
    """A random instance for the move tests (three classes or one, closed or open), a
    random class-ordered tour, neighbour lists and a search state long enough for
    every move: (cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht)."""
    c = tsp.euclidean_cost(rng.uniform(0, 100, (n_points, 2)))
    cc, cls = tsp._internal(c, list(rng.integers(1, 4, n_points - 1)) if classes else None, closed)
    n = cc.shape[0]
    t, pos = _shuffled_in_classes(rng, cls)
    ht = np.zeros(tk.SEARCH_STATE_LEN, np.int64)
    ht[2], ht[3] = n, -1
    return (cc, cls, n, n - 1 if closed else n - 2, t, pos, tk._neighbours(cc, cls, 10, 8),
            np.empty(n, np.int64), np.zeros(n, np.bool_), ht)


def _assert_move_made(gain, before, t, pos, cc, cls, fixed_hi, tail):
    """A move's gain is the cost change; the tour a permutation with the start first,
    classes sorted, the fixed end (an open route's dummy) `tail` in place."""
    n = t.size
    assert before - tsp.tour_cost(t, cc) == pytest.approx(gain, abs=1e-9) and gain > 0
    assert t[0] == 0 and np.array_equal(pos[t], np.arange(n)) and sorted(t) == list(range(n))
    assert np.array_equal(cls[t], np.sort(cls[t])) and np.array_equal(t[fixed_hi + 1:], tail)


@pytest.mark.parametrize("classes", [False, True])
@pytest.mark.parametrize("closed", [True, False])
def test_sequential_3opt_gain_is_exact_and_keeps_tour_valid(classes, closed):
    # _try_lk3 makes two 2-opt moves of which the first alone may lose: its returned
    # gain must be the cost change, the tour a permutation with the start first, the
    # classes sorted, the fixed end (an open route's dummy) in place; and it must
    # find moves where no single improving 2-opt move is left
    rng = np.random.default_rng(21)
    moves = after_2opt = 0
    for _ in range(6):
        cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht = _move_instance(rng, 70, classes, closed)
        for _sweep in range(10):
            while any(tk._try_two_opt(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi) > 0 for a in range(n)):
                pass  # a 2-opt local optimum: the first move below is one 2-opt cannot make
            first = True
            for a in rng.permutation(n):
                before, tail = tsp.tour_cost(t, cc), t[fixed_hi + 1:].copy()
                gain = tk._try_lk3(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi)
                if gain == 0.0:
                    continue
                moves += 1
                after_2opt += first
                first = False
                _assert_move_made(gain, before, t, pos, cc, cls, fixed_hi, tail)
    assert moves >= 10 and after_2opt >= 5, (moves, after_2opt)


def _try_at_every_node(move, rng, cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht):
    """Try `move` at every node in a random order: a try that finds nothing must leave
    the tour as it was, a move made must pass `_assert_move_made` and change positions
    inside the touched range only. Returns the number of moves made."""
    made = 0
    for a in rng.permutation(n):
        before, t_before = tsp.tour_cost(t, cc), t.copy()
        ht[2], ht[3] = n, -1
        gain = move(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi)
        if gain == 0.0:
            assert np.array_equal(t, t_before)
            continue
        made += 1
        _assert_move_made(gain, before, t, pos, cc, cls, fixed_hi, t_before[fixed_hi + 1:])
        changed = np.flatnonzero(t != t_before)
        assert ht[2] <= changed.min() and changed.max() <= ht[3]
    return made


@pytest.mark.parametrize("classes", [False, True])
@pytest.mark.parametrize("closed", [True, False])
def test_lin_kernighan_move_gain_is_exact_and_a_failed_chain_changes_nothing(classes, closed):
    # _try_lk_deep tries its 2-opt steps on a virtual tour and applies those up to the
    # chain's best closed tour: the returned gain must be the cost change, the tour a permutation
    # with the start first, the classes sorted, the fixed end in place; a chain that
    # finds nothing must leave the tour as it was (every step undone); and it must find
    # moves where neither 2-opt nor the sequential 3-opt move finds one
    rng = np.random.default_rng(33)
    moves = beyond_3opt = 0
    for _ in range(12):
        cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht = _move_instance(rng, 90, classes, closed)
        for _sweep in range(10):
            while any(tk._try_two_opt(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi) > 0 or
                      tk._try_lk3(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi) > 0 for a in range(n)):
                pass  # 2-opt and 3-opt optimal: what the chain finds now needs depth 3 or more
            made = _try_at_every_node(tk._try_lk_deep, rng, cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht)
            moves += made
            beyond_3opt += made > 0
    assert moves >= 3 and beyond_3opt >= 1, (moves, beyond_3opt)


def test_lk3_step_gain_is_exact_a_failed_step_changes_nothing_and_it_finds_more():
    # _try_lk3_deep applies each level's flips and undoes a step that never closes:
    # the returned gain must be the cost change, the tour a permutation with the
    # start first, every changed position inside the touched range (the ILS undoes a
    # rejected kick there only); a failed step must leave the tour as it was; and it
    # must find moves where 2-opt, Or-opt, Or-3opt and the chain of 2-opt steps find none
    rng = np.random.default_rng(8)
    moves = beyond = 0
    for _ in range(8):
        cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht = _move_instance(rng, 90, False, True)
        nbr = np.ascontiguousarray(nbr[:, :6])
        moves_before = (tk._try_two_opt, tk._try_or_opt, tk._try_or3opt, tk._try_lk_deep)
        for _sweep in range(10):
            while any(move(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi) > 0
                      for a in range(n) for move in moves_before):
                pass  # optimal for the other moves: what the step finds now they cannot
            made = _try_at_every_node(tk._try_lk3_deep, rng, cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht)
            moves += made
            beyond += made > 0
    assert moves >= 10 and beyond >= 5, (moves, beyond)


def _edges(t):
    return {frozenset((int(a), int(b))) for a, b in zip(t, np.roll(t, -1))}


@pytest.mark.parametrize("case, nodes, expected", [
    (1, (2, 3, 7, 6, -1, -1), [0, 1, 2, 6, 5, 4, 3, 7, 8, 9, 10, 11]),  # 2-opt
    (1, (10, 11, 2, 1, -1, -1), [0, 11, 2, 3, 4, 5, 6, 7, 8, 9, 10, 1]),  # its path over position 0
    (2, (2, 3, 7, 6, 9, 8), [0, 1, 2, 8, 7, 3, 4, 5, 6, 9, 10, 11]),  # two 2-opt moves
    (3, (2, 3, 8, 9, 5, 6), [0, 1, 2, 6, 7, 8, 3, 4, 5, 9, 10, 11]),  # t1 [t2..t5][t6..t3] t4
    (3, (9, 8, 3, 2, 6, 5), [0, 1, 2, 6, 7, 8, 3, 4, 5, 9, 10, 11]),  # the same walked backwards
    (4, (2, 3, 8, 9, 6, 5), [0, 1, 2, 5, 4, 3, 8, 7, 6, 9, 10, 11]),  # t1 [t2..t6][t5..t3] t4
])
def test_lk3_level_moves_make_the_tours_their_cases_name(case, nodes, expected):
    # each case of a level, made by 2-opt flips that keep the start at position 0: the
    # tour (as a cycle) is the reconnection its case names, and the undo journal
    # restores the tour exactly
    t = np.arange(12, dtype=np.int64)
    pos = t.copy()
    ht = np.zeros(tk.SEARCH_STATE_LEN, np.int64)
    n_flip = tk._lk3_apply(t, pos, ht, 0, case, *nodes)
    assert t[0] == 0 and np.array_equal(pos[t], np.arange(12))
    assert _edges(t) == _edges(np.array(expected))
    for k in range(n_flip - 1, -1, -1):
        tk._reverse(t, pos, ht[tk.LK3_FLIPS + 2 * k], ht[tk.LK3_FLIPS + 2 * k + 1])
    assert np.array_equal(t, np.arange(12))


def _improving_2opt_or_segment_swap(t, cc):
    """A brute-force search of every 2-opt move and every pure segment swap (the
    3-opt move without reversals) of the closed tour t: the best gain found."""
    n, cost, best = t.size, tsp.tour_cost(t, cc), 0.0
    for i in range(n - 1):
        for j in range(i + 2, n):
            best = max(best, cost - tsp.tour_cost(np.r_[t[:i + 1], t[i + 1:j + 1][::-1], t[j + 1:]], cc))
            for k in range(j + 1, n):
                best = max(best, cost - tsp.tour_cost(np.r_[t[:i + 1], t[j + 1:k + 1], t[i + 1:j + 1], t[k + 1:]], cc))
    return best


def test_lk3_step_optimum_admits_no_improving_2opt_or_segment_swap():
    # with every other node a candidate (7 nodes, 6 candidates) the step's first level
    # sees every 2-opt move and every pure segment swap, and the gain criterion keeps
    # none of them from some start (Lin and Kernighan's rotation argument): a tour on
    # which no node gains may admit no improving such move
    rng = np.random.default_rng(4)
    for _ in range(40):
        c = tsp.euclidean_cost(rng.uniform(0, 100, (7, 2)))
        cls = np.zeros(7, np.int64)
        nbr = np.ascontiguousarray(np.argsort(c + np.diag(np.full(7, np.inf)), axis=1)[:, :6])
        t = np.r_[0, 1 + rng.permutation(6)].astype(np.int64)
        pos = _positions(t)
        queue, inq, ht = np.empty(7, np.int64), np.zeros(7, np.bool_), np.zeros(tk.SEARCH_STATE_LEN, np.int64)
        ht[2], ht[3] = 7, -1
        for _round in range(200):
            if not any(tk._try_lk3_deep(a, t, pos, c, cls, nbr, queue, inq, ht, 1, 6) > 0 for a in range(7)):
                break
        assert _improving_2opt_or_segment_swap(t, c) <= 1e-9


def test_chain_virtual_tour_matches_the_reversals_applied():
    # the Lin-Kernighan chain looks positions and nodes up through its recorded
    # reversals instead of applying them: after each of 10 random reversals (nested,
    # disjoint, covering the ends) every look-up must equal the tour with them applied
    rng = np.random.default_rng(5)
    n = 60
    t = rng.permutation(n).astype(np.int64)
    pos = _positions(t)
    ht = np.zeros(tk.SEARCH_STATE_LEN, np.int64)
    real, real_pos = t.copy(), pos.copy()
    spans = [(0, n - 1), (1, 2), (5, 40), (10, 20), (41, 59)] + [tuple(sorted(rng.choice(n, 2, replace=False)))
                                                                  for _ in range(tk.LK_DEPTH - 5)]
    for depth, (lo, hi) in enumerate(spans, start=1):
        ht[tk.LK_REVERSALS + 2 * (depth - 1)], ht[tk.LK_REVERSALS + 2 * depth - 1] = lo, hi
        tk._reverse(real, real_pos, lo, hi)
        assert [tk._chain_pos(pos, v, ht, depth) for v in range(n)] == list(real_pos)
        assert [tk._chain_node(t, q, ht, depth) for q in range(-1, n + 1)] == [real[-1], *real, real[0]]
    assert np.array_equal(t[pos], np.arange(n))  # the tour itself untouched


def test_nearest_selection_matches_a_full_sort():
    rng = np.random.default_rng(8)
    c = rng.uniform(0, 1, (50, 50))
    cand = rng.permutation(50)[:37].astype(np.int64)
    for k in (0, 1, 5, 36, 37, 60):
        out = np.full(70, -1, np.int64)
        got = tk._nearest_of(c, 3, cand, 37, k, out, 2)
        assert got == min(k, 37)
        assert list(out[2:2 + got]) == list(cand[np.argsort(c[3, cand])][:got])
        assert (out[:2] == -1).all() and (out[2 + got:] == -1).all()


@pytest.mark.parametrize("closed", [True, False])
def test_renumbered_ils_on_large_instances_keeps_start_classes_and_end(closed):
    # from RENUMBER_MIN nodes the ILS solves a renumbered copy of the problem: the
    # tour it returns must be in the caller's numbers (same cost as recomputed), start
    # first, classes sorted, and match the ILS without renumbering on the same seed
    rng = np.random.default_rng(5)
    n_jobs = tk.RENUMBER_MIN + 20
    c = tsp.euclidean_cost(rng.uniform(0, 100, (n_jobs + 1, 2)))
    prio = list(rng.integers(1, 4, n_jobs))
    cc, cls = tsp._internal(c, prio, closed)
    n = cc.shape[0]
    fixed_hi = n - 1 if closed else n - 2
    args = (cc, cls, 30, 4, 10, 8, fixed_hi, 1 << 30, 0.05, 0.02, 1000, 1.0, 0.5)
    t, cost = tk._ils(*args)
    t_plain, cost_plain = tk._ils_core(cc, cls, cls, 0.0, *args[2:])
    assert t[0] == 0 and sorted(t) == list(range(n)) and np.array_equal(cls[t], np.sort(cls[t]))
    assert closed or t[-1] == n - 1  # the open route's dummy last
    assert cost == pytest.approx(tsp.tour_cost(t, cc), rel=1e-12)
    assert cost == pytest.approx(cost_plain, rel=1e-9)
    r = tsp.ils(c, prio, closed, seed=4, iterations=30)
    assert tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, n_jobs + 1)})
    assert r.cost == pytest.approx(route_cost(c, r.order, closed), rel=1e-12)


def test_in_place_moves_match_a_list_reference():
    # the kernels' segment moves work in place (no copies, no reference counting):
    # every Or-opt move (1..3 nodes, either side, reversed or not), rotation and
    # double bridge gives the list-built tour and keeps pos its inverse
    rng = np.random.default_rng(3)
    n = 23
    for _ in range(300):
        t = rng.permutation(n).astype(np.int64)
        pos = _positions(t)
        ref = list(t)
        kind = rng.integers(3)
        if kind == 0:
            L = int(rng.integers(1, 4))
            s = int(rng.integers(1, n - L))
            e = s + L - 1
            q = int(rng.choice([p for p in range(n) if p < s - 1 or p > e]))
            rev = bool(rng.integers(2))
            seg = ref[s:e + 1][::-1] if rev else ref[s:e + 1]
            rest = ref[:s] + ref[e + 1:]
            at = q + 1 if q < s else q - L + 1  # the gap's place once the segment is out
            ref = rest[:at] + seg + rest[at:]
            tk._move_segment(t, pos, s, e, q, rev)
        elif kind == 1:
            lo = int(rng.integers(0, n - 2))
            hi = int(rng.integers(lo + 1, n))
            m = int(rng.integers(1, hi - lo + 1))
            blk = ref[lo:hi + 1]
            ref = ref[:lo] + blk[m:] + blk[:m] + ref[hi + 1:]
            tk._rotate_left(t, pos, lo, hi, m)
        else:
            x, y, w, z = sorted(rng.choice(np.arange(1, n), 4, replace=False).tolist())
            ref = ref[:x] + ref[w:z] + ref[y:w] + ref[x:y] + ref[z:]
            queue, inq, ht = np.empty(n, np.int64), np.zeros(n, np.bool_), np.zeros(4, np.int64)
            ht[2], ht[3] = n, -1
            tk._double_bridge4(t, pos, x, y, w, z, queue, inq, ht)
        assert list(t) == ref
        assert np.array_equal(pos[t], np.arange(n))


def test_on_path_matches_the_cyclic_definition():
    # _on_path compares positions instead of taking them modulo n: for every a, x, b
    # and both directions it must agree with the modular definition, wrapping included
    rng = np.random.default_rng(11)
    n = 9
    t = rng.permutation(n).astype(np.int64)
    pos = _positions(t)
    for a, x, b in itertools.product(range(n), repeat=3):
        assert tk._on_path(pos, a, x, b, True) == ((pos[x] - pos[a]) % n <= (pos[b] - pos[a]) % n)
        assert tk._on_path(pos, a, x, b, False) == ((pos[a] - pos[x]) % n <= (pos[a] - pos[b]) % n)


def test_lk3_level_never_keeps_a_move_that_breaks_its_tabu_lists():
    # a level scans the tabu lists only for a move it returns or keeps: with each edge
    # of the move it makes from empty lists put on the list that forbids it (an added
    # edge among the removed ones, a removed edge among the added), it must make another
    # move, none of whose edges is forbidden; closing and open moves (the latter on tours
    # that 2-opt and Or-opt cannot improve), 2-opt and 3-opt
    rng = np.random.default_rng(12)
    seen = set()
    for instance in range(12):
        cc, cls, n, fixed_hi, t, pos, nbr, queue, inq, ht = _move_instance(rng, 60, False, True)
        nbr = np.ascontiguousarray(nbr[:, :6])
        while instance % 2 and any(move(a, t, pos, cc, cls, nbr, queue, inq, ht, 1, fixed_hi) > 0
                                   for a in range(n) for move in (tk._try_two_opt, tk._try_or_opt)):
            pass
        for t1 in range(n):
            seen |= _check_lk3_tabu(t, pos, cc, nbr, ht, t1, int(t[(pos[t1] + 1) % n]))
    assert {(False, True), (True, True), (True, False)} <= seen, seen


def _check_lk3_tabu(t, pos, cc, nbr, ht, t1, t2):
    """The check of the test above from the open edge (t1, t2): the kinds of move made
    ((3-opt, closes), none when the level makes none)."""
    ht[tk.LK3_REMOVED], ht[tk.LK3_REMOVED + 1] = t1, t2
    case, closes, t3, t4, t5, t6, _ = tk._lk3_level(t, pos, cc, nbr, t1, t2, cc[t1, t2], ht, 0, 1)
    if case == 0:
        return set()
    added, removed = _lk3_move_edges(case, t2, t3, t4, t5, t6)
    for edge, forbid_adding in [(e, True) for e in added] + [(e, False) for e in removed]:
        n_add, n_rem = (0, 2) if forbid_adding else (1, 1)
        at = tk.LK3_REMOVED + 2 if forbid_adding else tk.LK3_ADDED
        ht[at], ht[at + 1] = edge
        again = tk._lk3_level(t, pos, cc, nbr, t1, t2, cc[t1, t2], ht, n_add, n_rem)
        assert again[2:6] != (t3, t4, t5, t6)
        if again[0] == 0:
            continue
        made = _lk3_move_edges(again[0], t2, *again[2:6])
        made_added, made_removed = (set(map(frozenset, edges)) for edges in made)
        assert frozenset(edge) not in (made_added if forbid_adding else made_removed)
    return {(case > 1, bool(closes))}


def _lk3_move_edges(case, t2, t3, t4, t5, t6):
    """The edges a `_lk3_level` move of `case` adds and removes (a 2-opt move, case 1:
    one of each)."""
    if case == 1:
        return [(t2, t3)], [(t3, t4)]
    return [(t2, t3), (t4, t5)], [(t3, t4), (t5, t6)]
