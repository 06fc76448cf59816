"""Candidate lists by alpha-nearness (Helsgaun 2000, the candidates of LKH), for the
Lin-Kernighan ILS of `tsp_kernels` with one job class.

The alpha value of an edge (i, j) is how much the minimum 1-tree grows when it must
contain (i, j): for i, j != 0, d(i, j) minus the longest edge on the tree path from i
to j; for node 0 (the special node of the 1-tree, joined by its two cheapest edges),
d(0, j) minus the second of them. d is the cost transformed by node penalties,
d(i, j) = c(i, j) + pi_i + pi_j, where pi comes from a subgradient ascent on the
1-tree bound (Held and Karp 1970): the 1-tree then looks more like a tour, and the
edges of good tours have small alpha values far more reliably than they are short.

Everything runs on a sparse pool graph (each node's nearest nodes, from
`tsp_kernels._neighbours`), so that a 1-tree costs O(m log n) rather than the O(n^2)
of a dense Prim; the alpha values are computed only for the pool's edges.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from gcs.planning.indexed_heap import lower as _lower
from gcs.planning.indexed_heap import pop as _pop

ALPHA_POOL = 16  # nearest nodes per node among which the candidates are chosen
ASCENT_ITERATIONS = 50  # 1-trees of the ascent (0.55 ms each at N = 1000; 30 did as well, within noise)
ASCENT_STEP = (1.0, 0.01)  # Polyak step factor, first and last iteration (geometric)
NO_TREE = -1e300  # the bound of a pool graph that does not span every node


@nb.njit(cache=True, _nrt=False, inline="always")
def _listed(pool, a, b):
    """Whether b is in a's pool list."""
    for q in range(pool.shape[1]):
        if pool[a, q] == b:
            return True
    return False


@nb.njit(cache=True)
def pool_graph(c, pool):
    """The undirected graph of the pool lists (-1 pads a row) in compressed rows:
    node a's edges are adj[start[a]:start[a + 1]] with costs w, each edge once per end
    (an edge in both ends' lists is taken from the smaller end's: twice, it doubled
    Prim's scans for nothing)."""
    n = pool.shape[0]
    start = np.zeros(n + 1, np.int64)
    taken = np.zeros(pool.shape, np.bool_)  # the entries that add their edge
    for a in range(n):
        for q in range(pool.shape[1]):
            b = pool[a, q]
            if b >= 0 and not (b < a and _listed(pool, b, a)):
                taken[a, q] = True
                start[a + 1] += 1
                start[b + 1] += 1
    for a in range(n):
        start[a + 1] += start[a]
    fill = start[:-1].copy()
    adj = np.empty(start[n], np.int64)
    w = np.empty(start[n])
    for a in range(n):
        for q in range(pool.shape[1]):
            if taken[a, q]:
                b = pool[a, q]
                adj[fill[a]], w[fill[a]] = b, c[a, b]
                adj[fill[b]], w[fill[b]] = a, c[a, b]
                fill[a] += 1
                fill[b] += 1
    return start, adj, w


@nb.njit(cache=True)
def tree_scratch(n):
    """Arrays of `min_one_tree`: parent, insertion order, key, in-tree flag, the heap's
    nodes and each node's heap index, degree, node 0's two tree neighbours."""
    return (np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n), np.empty(n, np.bool_),
            np.empty(n, np.int64), np.empty(n, np.int64), np.empty(n, np.int64), np.empty(2, np.int64))


@nb.njit(cache=True, _nrt=False)
def _special_edges(start, adj, w, pi, two):
    """Node 0's two cheapest transformed edges into two[0], two[1]; returns their
    costs (second 1e300 when node 0 has fewer than two distinct neighbours)."""
    d1 = d2 = 1e300
    two[0] = two[1] = -1
    for e in range(start[0], start[1]):
        v = adj[e]
        if v == two[0] or v == two[1]:
            continue
        d = w[e] + pi[0] + pi[v]
        if d < d1:
            d2, two[1], d1, two[0] = d1, two[0], d, v
        elif d < d2:
            d2, two[1] = d, v
    return d1, d2


@nb.njit(cache=True, _nrt=False)
def min_one_tree(start, adj, w, pi, scratch):
    """Minimum 1-tree of the transformed costs on the pool graph: the spanning tree of
    nodes 1..n-1 (Prim from node 1; parent -1 at the root) and node 0's two cheapest
    edges (Held and Karp 1970). Fills `scratch` (`tree_scratch`): parent, the order
    nodes joined the tree (parents first), degrees. Returns the bound, the 1-tree's
    length minus 2 sum(pi), or NO_TREE when the pool graph does not span the nodes."""
    dad, order, key, in_tree, heap, where, deg, two = scratch
    n = pi.shape[0]
    for v in range(n):
        key[v], in_tree[v], dad[v], deg[v], where[v] = 1e300, False, -1, 0, -1
    key[1] = 0.0
    size = _lower(heap, where, key, 0, 1)
    joined, length = 0, 0.0
    while size > 0:  # Prim with decrease-key: each node in the heap once
        u, size = _pop(heap, where, key, size)
        in_tree[u] = True
        order[joined] = u
        joined += 1
        length += key[u]
        if dad[u] >= 0:
            deg[u] += 1
            deg[dad[u]] += 1
        for e in range(start[u], start[u + 1]):
            v = adj[e]
            d = w[e] + pi[u] + pi[v]
            if v != 0 and not in_tree[v] and d < key[v]:
                key[v], dad[v] = d, u
                size = _lower(heap, where, key, size, v)
    d1, d2 = _special_edges(start, adj, w, pi, two)
    if joined < n - 1 or d2 >= 1e300:
        return NO_TREE
    deg[0] = 2
    deg[two[0]] += 1
    deg[two[1]] += 1
    return length + d1 + d2 - 2.0 * pi.sum()


@nb.njit(cache=True)
def ascent(start, adj, w, n, upper, iterations):
    """Subgradient ascent on the 1-tree bound (Held and Karp 1970): pi += step * v,
    v = deg - 2 blended with the previous v as in Helsgaun 2000 (0.7, 0.3), Polyak's
    step (upper - bound) / |deg - 2|^2 times a factor falling from ASCENT_STEP[0] to
    ASCENT_STEP[1]; `upper` is a tour's cost. Returns the best pi and its bound."""
    pi = np.zeros(n)
    best_pi = pi.copy()
    v_prev = np.zeros(n)
    scratch = tree_scratch(n)
    deg = scratch[6]
    best = NO_TREE
    f0, f1 = ASCENT_STEP
    for it in range(iterations):
        bound = min_one_tree(start, adj, w, pi, scratch)
        if bound == NO_TREE:
            break
        if bound > best:
            best = bound
            best_pi[:] = pi
        norm = 0.0
        for v in range(n):
            norm += (deg[v] - 2) ** 2
        if norm == 0:  # the 1-tree is a tour: optimal
            break
        step = f0 * (f1 / f0) ** (it / max(1, iterations - 1)) * (upper - bound) / norm
        for v in range(n):
            g = deg[v] - 2
            pi[v] += step * (0.7 * g + 0.3 * v_prev[v])
            v_prev[v] = g
    return best_pi, best


@nb.njit(cache=True, _nrt=False)
def _path_maxima(a, dad, dad_w, order, beta, mark):
    """beta[j] = the longest edge on the tree path from a to every node j (Helsgaun's
    O(n) pass: the path from a to the root first, then every other node from its
    parent, parents before children)."""
    beta[a] = -1e300
    mark[a] = a
    j = a
    while dad[j] >= 0:
        beta[dad[j]] = max(beta[j], dad_w[j])
        mark[dad[j]] = a
        j = dad[j]
    for q in range(order.shape[0]):
        j = order[q]
        if mark[j] != a:
            beta[j] = max(beta[dad[j]], dad_w[j])


@nb.njit(cache=True)
def alpha_values(c, pool, pi):
    """alpha(a, pool[a, q]) for every pool entry (inf for padding, and everywhere when
    the pool graph does not span the nodes), on the minimum 1-tree of pi."""
    start, adj, w = pool_graph(c, pool)
    return _alpha_on_graph(c, pool, start, adj, w, pi)


@nb.njit(cache=True)
def _alpha_on_graph(c, pool, start, adj, w, pi):
    """`alpha_values` on the pool's graph (`pool_graph`), already built."""
    n = c.shape[0]
    scratch = tree_scratch(n)
    dad, order, dad_w, two = scratch[0], scratch[1][: n - 1], scratch[2], scratch[7]
    alpha = np.full(pool.shape, np.inf)
    if min_one_tree(start, adj, w, pi, scratch) == NO_TREE:
        return alpha
    # dad_w: Prim's key, the transformed cost of each node's tree edge to its parent
    second = c[0, two[1]] + pi[0] + pi[two[1]]  # node 0's longer 1-tree edge
    beta = np.empty(n)
    mark = np.full(n, -1, np.int64)
    for a in range(n):
        if a != 0:
            _path_maxima(a, dad, dad_w, order, beta, mark)
        for q in range(pool.shape[1]):
            b = pool[a, q]
            if b >= 0:
                d = c[a, b] + pi[a] + pi[b]
                alpha[a, q] = max(0.0, d - (second if a == 0 or b == 0 else beta[b]))
    return alpha


@nb.njit(cache=True)
def alpha_candidates(c, pool, upper, k, iterations):
    """Per node the k pool entries of smallest alpha (ties to the cheaper edge),
    sorted by cost: the moves stop at the first candidate that cannot gain, so the
    lists must be sorted that way. The pool's first k when the pool graph does not
    span the nodes. -1 pads short rows."""
    n = c.shape[0]
    start, adj, w = pool_graph(c, pool)
    pi, _ = ascent(start, adj, w, n, upper, iterations)
    alpha = _alpha_on_graph(c, pool, start, adj, w, pi)
    out = np.full((n, k), -1, np.int64)
    key = np.empty(pool.shape[1])
    for a in range(n):
        for q in range(pool.shape[1]):
            b = pool[a, q]
            alpha_aq = alpha[a, q] if alpha[a, q] < np.inf else 0.0  # no tree: by cost
            key[q] = np.inf if b < 0 else alpha_aq + 1e-9 * c[a, b]
        chosen = np.argsort(key)[:k]
        m = 0
        for q in chosen:
            if pool[a, q] >= 0:
                out[a, m] = pool[a, q]
                m += 1
        cost = np.empty(m)
        for q in range(m):
            cost[q] = c[a, out[a, q]]
        out[a, :m] = out[a, :m][np.argsort(cost)]
    return out
