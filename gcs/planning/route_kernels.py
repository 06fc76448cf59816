"""Compiled kernel of gcs.planning.routes: shortest routes from every route point over
the dense visibility graph (loaded through gcs.kernels, group "routes").

Dijkstra from each source s with one pruning that keeps it exact: a point t that s
sees directly is at its straight-line distance W[s, t] (the triangle inequality: no
route is shorter than the segment), so only the vertices hidden from s are ever
relaxed. Each pair of route points (the first len(rank) vertices) is searched once,
from the endpoint of lower rank, and a search stops once its hidden targets are
settled: ranking the points far from the middle first makes their searches (which
must cross the room) take the many pairs and the central ones, whose searches end
soon, the few (about 30 % less work than by index).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from gcs.planning.indexed_heap import lower as _lower
from gcs.planning.indexed_heap import pop as _pop

NO_PRED = -9999  # scipy.sparse.csgraph's value for "no predecessor"


@njit(cache=True)
def _from_source(W, s, rank, dist, pred, alt, heap, pos, hidden):
    """One source's row of dist and pred by the pruned search. By symmetry only the
    route points ranked after s are targets (the others search for s): the search
    stops when those are settled, every hidden vertex being relaxed until then (any
    may be on a route)."""
    n = W.shape[0]
    n_points = rank.shape[0]
    size, n_hidden, left = 0, 0, 0
    for t in range(n):
        pos[t] = -1
        alt[t] = np.inf
        dist[t] = W[s, t]
        pred[t] = NO_PRED
        if t == s:
            dist[t] = 0.0
        elif np.isfinite(W[s, t]):
            pred[t] = s
            size = _lower(heap, pos, dist, size, t)
        else:
            hidden[n_hidden] = t
            n_hidden += 1
            if t < n_points and rank[t] > rank[s]:
                left += 1
    since_compact = 0
    while size > 0 and left > 0:
        v, size = _pop(heap, pos, dist, size)
        if v < n_points and rank[v] > rank[s] and not np.isfinite(W[s, v]):
            left -= 1
        dv = dist[v]
        Wv = W[v]
        # a settled t has dist[t] <= dv <= dv + W[v, t]: it is never relaxed again
        for k in range(n_hidden):
            t = hidden[k]
            nd = dv + Wv[t]
            if nd < dist[t]:
                alt[t] = dist[t]
                dist[t] = nd
                pred[t] = v
                size = _lower(heap, pos, dist, size, t)
            elif nd < alt[t] and t != v:  # W[v, v] = 0 is no second way
                alt[t] = nd
        since_compact += 1
        if since_compact == 32:  # drop the settled ones from the list now and then
            since_compact = 0
            kept = 0
            for k in range(n_hidden):
                t = hidden[k]
                if pos[t] >= 0 or dist[t] > dv:
                    hidden[kept] = t
                    kept += 1
            n_hidden = kept


@njit(cache=True)
def _mark_ties(s, rank, dist, pred, alt, ambiguous):
    """Mark s and each route point ranked after it whose route from s passes a vertex with a
    second way in (a predecessor) exactly as short as its own. Nearly equal routes
    (collinear nodes along a box edge, whose sums differ in the last bits) are no
    ambiguity: every search keeps the strictly shorter one."""
    for t in range(rank.shape[0]):
        if rank[t] <= rank[s]:
            continue
        u = t
        while u != s and u >= 0:
            if alt[u] == dist[u]:
                ambiguous[s] = True
                ambiguous[t] = True
                break
            u = pred[u]


@njit(cache=True)
def routes_from_points(W, rank):
    """(dist, pred, ambiguous): dist and pred (n_points, n) the shortest route lengths
    and predecessors from each of the first n_points = len(rank) vertices to the route
    points of higher rank (rank a permutation of 0..n_points-1; the other pairs follow
    by symmetry) and the vertices on their routes; W (n, n) the
    visible segments' lengths, inf where blocked. ambiguous (n_points,) marks the
    points with a route that ties with another one (symmetric rooms): which of equal
    routes a search picks depends on its queue, so the caller settles those its own
    way."""
    n = W.shape[0]
    n_points = rank.shape[0]
    dist = np.empty((n_points, n))
    pred = np.empty((n_points, n), dtype=np.int64)
    alt = np.empty(n)
    heap = np.empty(n, dtype=np.int64)
    pos = np.empty(n, dtype=np.int64)
    hidden = np.empty(n, dtype=np.int64)
    ambiguous = np.zeros(n_points, dtype=np.bool_)
    for s in range(n_points):
        _from_source(W, s, rank, dist[s], pred[s], alt, heap, pos, hidden)
        _mark_ties(s, rank, dist[s], pred[s], alt, ambiguous)
    return dist, pred, ambiguous


@njit(cache=True)
def _enters_box(p, q, lo, hi, tol):
    """routes._hit_one_box for one segment p-q and one box, the same operations in
    the same order (a segment touching a face, an edge or a corner does not enter)."""
    tmin, tmax = -np.inf, np.inf
    length = 0.0
    for a in range(3):
        d = q[a] - p[a]
        length += d * d
        if abs(d) < 1e-15:
            inside = p[a] > lo[a] + tol and p[a] < hi[a] - tol
            lo_ax, hi_ax = (-np.inf, np.inf) if inside else (np.inf, -np.inf)
        else:
            t1, t2 = (lo[a] - p[a]) / d, (hi[a] - p[a]) / d
            lo_ax, hi_ax = min(t1, t2), max(t1, t2)
        tmin, tmax = max(tmin, lo_ax), min(tmax, hi_ax)
    tmin, tmax = max(tmin, 0.0), min(tmax, 1.0)
    return (tmax - tmin) * max(np.sqrt(length), 1e-12) > tol * 10


@njit(cache=True)
def visibility_lengths(allp, lo, hi):
    """(n, n): the length of segment i-j (at least 1e-12) where it enters no box
    (routes.segments_hit_boxes, tested from the lower index), inf where it does, 0 on
    the diagonal."""
    n = allp.shape[0]
    W = np.empty((n, n))
    for i in range(n):
        W[i, i] = 0.0
        p = allp[i]
        for j in range(i + 1, n):
            q = allp[j]
            free = True
            for b in range(lo.shape[0]):
                overlap = True
                for a in range(3):
                    if max(p[a], q[a]) < lo[b, a] or min(p[a], q[a]) > hi[b, a]:
                        overlap = False
                if overlap and _enters_box(p, q, lo[b], hi[b], 1e-9):
                    free = False
                    break
            w = np.inf
            if free:
                dx, dy, dz = p[0] - q[0], p[1] - q[1], p[2] - q[2]
                w = max(np.sqrt(dx * dx + dy * dy + dz * dz), 1e-12)
            W[i, j] = w
            W[j, i] = w
    return W
