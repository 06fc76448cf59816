"""Alpha-nearness candidates (Helsgaun 2000) for the Lin-Kernighan ILS: the 1-tree
bound, the ascent, the alpha values against forced-edge 1-trees computed by brute
force, and the candidate lists. Seeded random instances."""

import numpy as np
import pytest

from gcs.planning import alpha_nearness as an
from gcs.planning import tsp
from gcs.planning import tsp_kernels as tk
from gcs.planning import tsp_settings


def full_pool(n):
    return np.array([[b for b in range(n) if b != a] for a in range(n)], np.int64)


def prim_length(d, nodes):
    """Minimum spanning tree length over `nodes` of the dense matrix d (reference)."""
    nodes = list(nodes)
    inside, length = {nodes[0]}, 0.0
    while len(inside) < len(nodes):
        u, v = min(((u, v) for u in inside for v in nodes if v not in inside), key=lambda e: d[e])
        inside.add(v)
        length += d[u, v]
    return length


def one_tree_length(d, forced=None):
    """Minimum 1-tree (node 0 special) of d, containing the edge `forced` when given."""
    n = d.shape[0]
    d = d.copy()
    extra = 0.0
    if forced is not None and 0 not in forced:
        a, b = forced
        extra = d[a, b] + 1e6
        d[a, b] = d[b, a] = -1e6  # Prim must take it
    tree = prim_length(d, range(1, n)) + extra
    row = sorted((d[0, j], j) for j in range(1, n))
    if forced is not None and 0 in forced:
        b = forced[1] if forced[0] == 0 else forced[0]
        return tree + d[0, b] + min(x for x, j in row if j != b)
    return tree + row[0][0] + row[1][0]


def transformed(c, pi):
    return c + pi[:, None] + pi[None, :]


@pytest.mark.parametrize("seed", range(4))
def test_alpha_values_match_forced_edge_one_trees(seed):
    rng = np.random.default_rng(seed)
    n = 10
    c = tsp.euclidean_cost(rng.uniform(0, 100, (n, 2)))
    pi = rng.normal(0, 5, n)  # the values must hold on the transformed costs too
    pool = full_pool(n)
    alpha = an.alpha_values(c, pool, pi)
    d = transformed(c, pi)
    base = one_tree_length(d)
    for a in range(n):
        for q, b in enumerate(pool[a]):
            assert alpha[a, q] == pytest.approx(one_tree_length(d, (a, b)) - base, abs=1e-7), (a, b)


@pytest.mark.parametrize("seed", range(4))
def test_one_tree_bound_stays_below_the_optimum_and_the_ascent_raises_it(seed):
    rng = np.random.default_rng(10 + seed)
    n = 11
    c = tsp.euclidean_cost(rng.uniform(0, 100, (n, 2)))
    opt = tsp.held_karp(c).cost
    start, adj, w = an.pool_graph(c, full_pool(n))
    bound0 = an.min_one_tree(start, adj, w, np.zeros(n), an.tree_scratch(n))
    assert bound0 == pytest.approx(one_tree_length(c), rel=1e-12)
    pi, bound = an.ascent(start, adj, w, n, opt * 1.05, 60)
    assert bound0 - 1e-9 <= bound <= opt + 1e-9
    again = an.min_one_tree(start, adj, w, pi, an.tree_scratch(n))
    assert again == pytest.approx(bound, rel=1e-12)  # the pi returned is the best one's


def test_ascent_closes_most_of_the_bound_gap_on_a_large_instance():
    # 2-D uniform: the Held-Karp bound is within about 1 % of the optimum; the plain
    # minimum 1-tree is about 10 % below it
    rng = np.random.default_rng(3)
    c = tsp.euclidean_cost(rng.uniform(0, 100, (400, 2)))
    cc, cls = tsp._internal(c, None, True)
    tour = tsp.ils(c, seed=0).cost
    start, adj, w = an.pool_graph(cc, tk._neighbours(cc, cls, an.ALPHA_POOL, 8))
    bound0 = an.min_one_tree(start, adj, w, np.zeros(400), an.tree_scratch(400))
    _, bound = an.ascent(start, adj, w, 400, tour, an.ASCENT_ITERATIONS)
    assert bound0 < 0.93 * tour
    assert 0.975 * tour < bound < tour


def test_candidates_are_sorted_by_cost_and_hold_the_tree_edges():
    rng = np.random.default_rng(4)
    n, k = 300, 6
    c = tsp.euclidean_cost(rng.uniform(0, 100, (n, 2)))
    cc, cls = tsp._internal(c, None, True)
    pool = tk._neighbours(cc, cls, an.ALPHA_POOL, 8)
    out = an.alpha_candidates(cc, pool, tsp.ils(c, seed=0).cost, k, 30)
    alpha = an.alpha_values(cc, pool, np.zeros(n))  # any pi: alpha 0 only on tree edges
    for a in range(n):
        row = list(out[a])
        assert len(set(row)) == k and a not in row and -1 not in row
        assert all(b in pool[a] for b in row)
        assert list(cc[a, row]) == sorted(cc[a, row])
    # the lists differ from the nearest ones (else the ascent did nothing for them)
    assert sum(set(out[a]) != set(pool[a, :k]) for a in range(n)) > n // 2
    few = an.alpha_candidates(cc, pool, 1.0, 4, 0)  # no ascent: pi = 0, 4 of each pool
    for a in range(n):
        zero = {b for q, b in enumerate(pool[a]) if b >= 0 and alpha[a, q] == 0.0}  # its 1-tree edges
        assert zero <= set(few[a]) if len(zero) <= 4 else set(few[a]) <= zero  # chosen first


def test_candidates_fall_back_to_the_nearest_when_the_pool_graph_is_split():
    # two clusters 1000 apart, each node's pool its 5 nearest: no spanning tree, so
    # no alpha values; the lists are then the pool's nearest
    rng = np.random.default_rng(5)
    p = np.r_[rng.uniform(0, 10, (20, 2)), rng.uniform(1000, 1010, (20, 2))]
    c = tsp.euclidean_cost(p)
    pool = np.argsort(c, axis=1)[:, 1:6].astype(np.int64)
    start, adj, w = an.pool_graph(c, pool)
    assert an.min_one_tree(start, adj, w, np.zeros(40), an.tree_scratch(40)) == an.NO_TREE
    assert np.isinf(an.alpha_values(c, pool, np.zeros(40))).all()
    out = an.alpha_candidates(c, pool, 100.0, 3, 10)
    assert np.array_equal(out, pool[:, :3])


def test_local_double_bridges_have_short_adjacent_blocks_and_some_are_global():
    np.random.seed(0)
    local = wide = 0
    for _ in range(1600):
        x, y, w, z = tk._draw_bridge(1, 999, 1 << 30, True)
        assert 1 <= x < y < w < z <= 1000
        local += max(y - x, w - y, z - w) <= tk.SEGMENT_KICK_MAX
        wide += z - x > 3 * tk.SEGMENT_KICK_MAX
    assert local >= 1400  # 15 in 16 local, and a global one can be short
    assert wide >= 30  # about 1 in 16 global, most of those wider than three blocks
    np.random.seed(0)
    short = 0
    for _ in range(320):  # a short span: blocks of at most a third of it, so they fit
        x, y, w, z = tk._draw_bridge(1, 199, 1 << 30, True)
        assert 1 <= x < y < w < z <= 200
        short += max(y - x, w - y, z - w) <= 199 // 3
    assert short >= 280  # 15 in 16 (300) local
    np.random.seed(0)
    for _ in range(200):  # an explicit kick_len keeps its meaning: every draw within it
        x, y, w, z = tk._draw_bridge(1, 999, 40, True)
        assert z - x <= 40
    np.random.seed(0)
    spans = [np.subtract(*tk._draw_bridge(1, 999, 1 << 30, False)[3::-3]) for _ in range(100)]
    assert sum(s > 3 * tk.SEGMENT_KICK_MAX for s in spans) > 30  # with classes the old draw: mostly wide


def test_alpha_candidates_only_for_one_class_closed_tours_of_the_lin_kernighan_sizes():
    n = tk.ALPHA_MIN_NODES + 11
    one = np.r_[0, np.ones(n - 1, np.int64)]
    t = np.arange(n, dtype=np.int64)
    assert tk._uses_alpha(t, one, n - 1)
    assert not tk._uses_alpha(t, one, n - 2)  # an open route (its dummy end fixed last)
    m = tk.ALPHA_MIN_NODES - 1
    assert not tk._uses_alpha(t[:m], one[:m], m - 1)
    # three classes where node 1 and node n-1 are of the same class: the test must read
    # the class-sorted tour, not the node numbers (a bug that cost 0.2 % at N = 200)
    cls = np.r_[0, np.tile([2, 1, 3], n // 3 + 1)[: n - 2], 2].astype(np.int64)
    assert cls[1] == cls[n - 1]
    t3 = np.r_[0, 1 + np.argsort(cls[1:], kind="stable")].astype(np.int64)
    assert not tk._uses_alpha(t3, cls, n - 1)


def test_wider_candidate_lists_and_fewer_kicks_from_the_wide_size_on():
    # from WIDE_CANDIDATES_MIN_NODES nodes a closed one-class tour takes one more alpha
    # candidate per node (its LK3 levels as many) and WIDE_KICK_SHARE of the kicks; a
    # penalised solve (three classes) neither
    wide = tsp_settings.WIDE_CANDIDATES_MIN_NODES
    assert tk._alpha_width(wide - 1, False) == tk.ALPHA_CANDIDATES
    assert tk._alpha_width(wide, False) == tk.WIDE_ALPHA_CANDIDATES == tk.ALPHA_CANDIDATES + 1
    assert tk._alpha_width(wide, True) == tk.ALPHA_CANDIDATES  # a penalised solve keeps six
    below = tsp.default_iterations(wide - 2, True, wide - 1, True)
    at = tsp.default_iterations(wide - 1, True, wide, True)
    assert at == int(below * tsp_settings.WIDE_KICK_SHARE) or at == int((below + 1) * tsp_settings.WIDE_KICK_SHARE)
    pen_below = tsp.default_iterations(wide - 2, False, wide - 1, True)
    assert tsp.default_iterations(wide - 1, False, wide, True) >= pen_below  # not the penalised solve
    # a solve at that size on the wider lists: a tour of every node, its cost exact, and
    # far below the nearest-neighbour tour it starts from
    rng = np.random.default_rng(11)
    c = tsp.euclidean_cost(rng.uniform(0, 100, (wide, 2)))
    r = tsp.ils(c, seed=2, iterations=20)
    assert sorted(r.order) == list(range(1, wide))
    assert r.cost == pytest.approx(tsp.tour_cost(np.r_[0, r.order].astype(np.int64), c), rel=1e-12)
    nn = tk._nearest_neighbour_start(c, np.zeros(wide, np.int64))
    assert r.cost < 0.85 * tsp.tour_cost(nn, c)  # a local optimum is far below the greedy tour


@pytest.mark.parametrize("seed", range(6))
def test_pool_graph_lists_each_pool_edge_once_per_end_and_prim_finds_its_minimum_tree(seed):
    # an edge in both ends' pool lists is one edge of the graph (twice it doubled Prim's
    # scans), and the decrease-key Prim on the sparse graph gives the minimum 1-tree of
    # the costs restricted to the pool's edges (brute force; penalties included), or
    # NO_TREE where those edges do not span the nodes
    rng = np.random.default_rng(30 + seed)
    n = 40
    c = tsp.euclidean_cost(rng.uniform(0, 100, (n, 2)))
    pool = tk._neighbours(c, np.zeros(n, np.int64), 5, 0)
    start, adj, w = an.pool_graph(c, pool)
    rows = [list(adj[start[a]:start[a + 1]]) for a in range(n)]
    edges = {frozenset((a, int(b))) for a in range(n) for b in pool[a] if b >= 0}
    assert all(len(r) == len(set(r)) for r in rows)
    assert {frozenset((a, int(b))) for a in range(n) for b in rows[a]} == edges
    assert sum(len(r) for r in rows) == 2 * len(edges)
    pi = rng.normal(0, 3, n)
    d = np.full((n, n), 1e9)  # edges outside the pool: never taken while the pool spans
    for e in edges:
        a, b = tuple(e)
        d[a, b] = d[b, a] = c[a, b] + pi[a] + pi[b]
    bound = an.min_one_tree(start, adj, w, pi, an.tree_scratch(n))
    expected = one_tree_length(d) - 2 * pi.sum()
    if expected > 1e8:  # the pool graph does not span the nodes
        assert bound == an.NO_TREE
    else:
        assert bound == pytest.approx(expected, rel=1e-12)
