"""Compiled kernels of the job-ordering solvers (`gcs.planning.tsp` is the API and
documents the methods): numba, cached, and compiled ahead of time into the
extension `gcs._aot_kernels` by `python -m gcs.aot` (make setup), so that a cold
`gcs plan` neither imports numba nor initialises LLVM.

A tour is an int64 array `t` with the start at position 0 and `pos` its inverse;
classes `cls` per node; costs `c` a C-contiguous float64 matrix with blocked edges
set to a large finite value.

The kernels that allocate nothing are compiled with `_nrt=False` (numba's reference
counting off): with it on, numba increments and decrements the count of every array
argument at each call, inlined or not, atomic operations that took 58 % of the ILS time
(perf at N = 200). Without it they cannot allocate, so they work in place (reversals,
no array copies); the allocating set-up stays in `_ils_core`.
N = 200, 2400 kicks: 58 -> 27 ms per instance, the same tours (issue 15).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from gcs.planning.alpha_nearness import ALPHA_POOL, ASCENT_ITERATIONS, alpha_candidates
from gcs.planning.tsp_settings import LK3_STEP_MIN_NODES, LK_DEEP_MIN_NODES, uses_wide_candidates

GAIN_EPS = 1e-10  # a move must gain more than this (rounding noise would cycle)
OR_OPT_MAX = 3  # Or-opt moves segments of 1..3 nodes (Or 1976)
USE_BOUNDARY = True
P_SECOND_BOUNDARY = 0.3  # boundary kicks that move a second boundary (see tsp.BOUNDARY_KICKS)
BOUNDARY_DRAWS = 3  # a boundary kick makes the cheapest of this many random boundary moves
USE_LK3 = True  # sequential 3-opt with reversals (`_try_lk3`), from LK3_MIN_NODES nodes on where
# the deeper `_try_lk_deep` is not used (with classes):
# at equal time (interleaved, 2-3 seeds per instance, loaded machine) N = 1000: 0.37 % with
# instead of 0.46 % without; N = 200: 0.049 % with instead of 0.032 % without (0.041 vs 0.019 %
# with three classes): the move costs more there than it finds (issue 15)
LK3_MIN_NODES = 500
LK_BREADTH = 5  # second-step candidates of `_lk_second`
RENUMBER_MIN = 500  # nodes from which `_ils` renumbers them along a tour: 724 -> 614 ms at N = 1000, same tours (issue 15)
USE_OR3OPT = True  # segment insertion of any length: at equal time 0.2 % instead of 0.36 % (N = 200)
# With one class from ALPHA_MIN_NODES: this many alpha-nearest candidates per node (`alpha_nearness`)
# in place of the nearest; N = 1000, with the local kicks, 11 instances: 0.126 -> 0.084 % above the
# best seen, fast_tsp at equal time 0.024 % (5 or 8 candidates, 100 ascent steps: within noise)
ALPHA_CANDIDATES = 6
# Where tsp_settings.uses_wide_candidates (measured there), so not in a penalised solve
# (`_ils_penalised`): three classes, N = 1000, 8 instances x 2 seeds, above the best seen 0.029 %
# with six, 0.099 % with seven at the same kicks (issue 15)
WIDE_ALPHA_CANDIDATES = 7
# from the LK3 step's size on (with the chain of 2-opt steps alone they did worse at N = 200: 0.021 ->
# 0.026 %, 80 instances; with the LK3 step see tsp_settings)
ALPHA_MIN_NODES = LK3_STEP_MIN_NODES


_uses_wide = nb.njit(cache=True, _nrt=False, inline="always")(uses_wide_candidates)


@nb.njit(cache=True, _nrt=False, inline="always")
def _alpha_width(n, penalised):
    """Alpha-nearness candidates per node of an n-node solve."""
    return WIDE_ALPHA_CANDIDATES if _uses_wide(n, penalised) else ALPHA_CANDIDATES


# Local kicks and the acceptance slack: numbers from fast_tsp's source documentation
# (its local_search.rs: three segments of 1..200 nodes, one global kick in 16,
# record-to-record slack 0.1 of a mean edge), measured here (issue 15): one class, N = 1000,
# 11 instances, the same kicks and time, above the best seen: 0.182 -> 0.136 % with the local
# kicks, 0.126 % with the slack too; blocks of up to 100 or 400 nodes, slack 0.05 or 0.3: not better
SEGMENT_KICK_MAX = 200  # a double bridge's blocks are 1..this many nodes long, adjacent
GLOBAL_KICK_ONE_IN = 16  # one double bridge in this many draws its cuts anywhere
ACCEPT_SLACK_PER_EDGE = 0.1  # accept tours up to this share of the mean edge above the best


@nb.njit(cache=True, _nrt=False)
def tour_cost(t, c):
    s = 0.0
    n = t.shape[0]
    for i in range(n):
        s += c[t[i], t[(i + 1) % n]]
    return s


@nb.njit(cache=True)
def _held_karp(c, cls, closed):
    n = c.shape[0]
    m = n - 1  # jobs are nodes 1..n-1, bit k-1 for node k
    full = (1 << m) - 1
    need = np.zeros(m, np.int64)  # jobs of more urgent classes must come first
    for k in range(m):
        for j in range(m):
            if cls[j + 1] < cls[k + 1]:
                need[k] |= 1 << j
    dp = np.full((1 << m, m), np.inf)
    parent = np.full((1 << m, m), -1, np.int64)
    for k in range(m):
        if need[k] == 0:
            dp[1 << k, k] = c[0, k + 1]
    for mask in range(1, full + 1):
        for j in range(m):
            v = dp[mask, j]
            if v == np.inf:
                continue
            for k in range(m):
                bit = 1 << k
                if mask & bit or (need[k] & mask) != need[k]:
                    continue
                w = v + c[j + 1, k + 1]
                if w < dp[mask | bit, k]:
                    dp[mask | bit, k] = w
                    parent[mask | bit, k] = j
    best, last = np.inf, -1
    for j in range(m):
        w = dp[full, j] + (c[j + 1, 0] if closed else 0.0)
        if w < best:
            best, last = w, j
    t = np.zeros(n, np.int64)
    mask = full
    for p in range(n - 1, 0, -1):
        t[p] = last + 1
        prev = parent[mask, last]
        mask ^= 1 << last
        last = prev
    return t, best


@nb.njit(cache=True)
def _seg_bounds(cls, t):
    """lo[p], hi[p]: the priority segment (positions) containing position p."""
    n = t.shape[0]
    lo = np.zeros(n, np.int64)
    hi = np.zeros(n, np.int64)
    start = 0
    for p in range(1, n + 1):
        if p == n or cls[t[p]] != cls[t[start]]:
            for q in range(start, p):
                lo[q] = start
                hi[q] = p - 1
            start = p
    return lo, hi


@nb.njit(cache=True)
def _ga_should_stop(hist, i, eps_h, eps_d, w_min):
    """Stopping rule (3.35). Thesis erratum: the printed rule stops at once; repaired.

    As printed: stop when 1 - J(s_i)/J(s_iprev) < eps_d, iprev = floor(eps_h i). At
    i = 0 iprev = i and the left side is 1 - J/J = 0 < eps_d, so the GA stops before
    its first generation; for i < 1/(1 - eps_h) it still compares a generation with
    itself or its predecessor, and the best of consecutive generations almost never
    differs by eps_d = 10 %, so it stops after a few generations with a poor tour.
    Repair: evaluate the rule only once its window i - iprev spans at least w_min
    generations (i >= w_min / (1 - eps_h)), i.e. "the last 10 % of the run improved the
    best tour by less than eps_d". With the printed eps_d = 0.1 this still stops far too
    early for N >= 30 (tested), so the default eps_d is 0.01; see `gcs bench tsp`.
    """
    ip = int(math.floor(eps_h * i))
    if i - ip < w_min:
        return False
    return 1.0 - hist[i] / hist[ip] < eps_d


@nb.njit(cache=True)
def _ga_initial_population(c, base, lo, hi, pop_size):
    """S0 of Algorithm 1: random permutations inside each priority segment."""
    n = base.shape[0]
    pop = np.empty((pop_size, n), np.int64)
    cost = np.empty(pop_size)
    for k in range(pop_size):
        t = base.copy()
        p = 0
        while p < n:
            a, b = lo[p], hi[p]
            for q in range(b, a, -1):  # Fisher-Yates inside [a, b]
                r = a + np.random.randint(0, q - a + 1)
                tmp = t[q]
                t[q] = t[r]
                t[r] = tmp
            p = b + 1
        pop[k] = t
        cost[k] = tour_cost(t, c)
    return pop, cost


@nb.njit(cache=True)
def _thesis_ga(c, cls, pop_size, max_gen, eps_h, eps_d, w_min, seed):
    np.random.seed(seed)
    n = c.shape[0]
    base = np.argsort(cls, kind="mergesort")
    lo, hi = _seg_bounds(cls, base)
    # movable positions: segments of length >= 2 (start, dummy never move)
    movable = np.empty(n, np.int64)
    n_mov = 0
    for p in range(n):
        if hi[p] > lo[p]:
            movable[n_mov] = p
            n_mov += 1
    pop, cost = _ga_initial_population(c, base, lo, hi, pop_size)
    hist = np.empty(max_gen + 1)
    best_t = pop[np.argmin(cost)].copy()
    hist[0] = cost.min()
    nxt = np.empty_like(pop)
    ncost = np.empty(pop_size)
    gen = 0
    for gen in range(1, max_gen + 1):
        perm = np.random.permutation(pop_size)
        for g in range(pop_size // 4):  # random groups G of four
            bi = perm[4 * g]
            for q in range(1, 4):
                if cost[perm[4 * g + q]] < cost[bi]:
                    bi = perm[4 * g + q]
            s = pop[bi]
            nxt[4 * g] = s
            ncost[4 * g] = cost[bi]
            if n_mov == 0:
                for q in range(1, 4):
                    nxt[4 * g + q] = s
                    ncost[4 * g + q] = cost[bi]
                continue
            # a, b inside one priority segment ("local permutations")
            a = movable[np.random.randint(0, n_mov)]
            b = lo[a] + np.random.randint(0, hi[a] - lo[a] + 1)
            x, y = min(a, b), max(a, b)
            # A: reverse s[x..y]
            tA = s.copy()
            for q in range(y - x + 1):
                tA[x + q] = s[y - q]
            # B: swap s[a], s[b]
            tB = s.copy()
            tB[a] = s[b]
            tB[b] = s[a]
            # C: take s[a] out and insert it at b, shifting the ones between
            tC = s.copy()
            if a < b:
                for q in range(a, b):
                    tC[q] = s[q + 1]
            else:
                for q in range(a, b, -1):
                    tC[q] = s[q - 1]
            tC[b] = s[a]
            nxt[4 * g + 1] = tA
            nxt[4 * g + 2] = tB
            nxt[4 * g + 3] = tC
            ncost[4 * g + 1] = tour_cost(tA, c)
            ncost[4 * g + 2] = tour_cost(tB, c)
            ncost[4 * g + 3] = tour_cost(tC, c)
        pop, nxt = nxt, pop
        cost, ncost = ncost, cost
        k = np.argmin(cost)
        if cost[k] < hist[gen - 1]:
            best_t = pop[k].copy()
            hist[gen] = cost[k]
        else:
            hist[gen] = hist[gen - 1]
        if _ga_should_stop(hist, gen, eps_h, eps_d, w_min):
            break
    return best_t, hist[gen], gen


@nb.njit(cache=True)
def _nearest_of(c, a, cand, m, k, out, start):
    """The k nodes of cand[:m] nearest to a, written to out[start:], sorted: insertion
    into a sorted buffer of k, O(m) when most candidates lose to the k-th (a full
    argsort per node was 77 ms of a 520 ms solve at N = 1000; issue 15)."""
    kk = min(k, m)
    if kk <= 0:
        return 0
    d = np.empty(kk)
    got = 0
    for q in range(m):
        v = cand[q]
        dv = c[a, v]
        if got == kk and dv >= d[kk - 1]:
            continue
        r = got if got < kk else kk - 1
        while r > 0 and d[r - 1] > dv:
            d[r] = d[r - 1]
            out[start + r] = out[start + r - 1]
            r -= 1
        d[r] = dv
        out[start + r] = v
        if got < kk:
            got += 1
    return kk


@nb.njit(cache=True)
def _neighbours(c, cls, k, k_adj):
    """Per node, its k nearest nodes of the same class and its k_adj nearest of an
    adjacent class (only those make useful new edges: every move keeps the class
    order, and a plain k-nearest list would be mostly other classes'), merged by
    distance (a node alone in its class, like the start, gets k + k_adj of the
    adjacent classes). -1 pads short lists."""
    n = c.shape[0]
    width = min(k + k_adj, n - 1)
    nb_ = np.full((n, width), -1, np.int64)
    same = np.empty(n, np.int64)
    adj = np.empty(n, np.int64)
    row = np.empty(k + k_adj, np.int64)
    top = cls.max()  # the last class is adjacent to the start's class 0 (closing edge)
    for a in range(n):
        ms = ma = 0
        for b in range(n):
            d_cls = abs(cls[b] - cls[a])
            if b == a:
                continue
            if d_cls == 0:
                same[ms] = b
                ms += 1
            elif d_cls == 1 or d_cls == top:
                adj[ma] = b
                ma += 1
        got = _nearest_of(c, a, same, ms, k, row, 0)
        got += _nearest_of(c, a, adj, ma, k + k_adj - got, row, got)
        d = np.empty(got)
        for q in range(got):
            d[q] = c[a, row[q]]
        order = np.argsort(d)
        for q in range(min(got, width)):
            nb_[a, q] = row[order[q]]
    return nb_


@nb.njit(cache=True, _nrt=False, inline="always")
def _reverse(t, pos, i, j):
    while i < j:
        a, b = t[i], t[j]
        t[i], t[j] = b, a
        pos[b], pos[a] = i, j
        i += 1
        j -= 1


@nb.njit(cache=True, _nrt=False, inline="always")
def _move_segment(t, pos, s, e, q, rev):
    """Move t[s..e], at most 3 nodes (Or-opt), into the gap after position q (q < s-1
    or q > e), reversed if rev: the nodes held in scalars (first, middle, last in the
    new order) while the stretch between shifts in one pass (three reversals took two
    passes; issue 15)."""
    L = e - s + 1
    v0, v2 = (t[e], t[s]) if rev else (t[s], t[e])
    v1 = t[s + 1] if L == 3 else v0  # the middle node
    if q > e:  # [s..e][e+1..q] -> [e+1..q][segment]
        for p in range(e + 1, q + 1):
            t[p - L] = t[p]
            pos[t[p - L]] = p - L
        lo = q - L + 1
    else:  # [q+1..s-1][s..e] -> [segment][q+1..s-1]
        for p in range(s - 1, q, -1):
            t[p + L] = t[p]
            pos[t[p + L]] = p + L
        lo = q + 1
    t[lo] = v0
    pos[v0] = lo
    if L >= 2:
        t[lo + L - 1] = v2
        pos[v2] = lo + L - 1
    if L == 3:
        t[lo + 1] = v1
        pos[v1] = lo + 1


@nb.njit(cache=True, _nrt=False, inline="always")
def _push(queue, inq, head_tail, v):
    if not inq[v]:
        inq[v] = True
        n = queue.shape[0]
        queue[head_tail[1] % n] = v
        head_tail[1] += 1


@nb.njit(cache=True, _nrt=False, inline="always")
def _touch(ht, lo, hi):
    """Widen the touched range ht[2]..ht[3] of tour positions (the ILS undoes a
    rejected kick over that range only, not over the whole tour)."""
    if lo < ht[2]:
        ht[2] = lo
    if hi > ht[3]:
        ht[3] = hi


@nb.njit(cache=True, _nrt=False, inline="always")
def _gap_ok(t, cls, q, k, closed_gap_cls):
    """May a node of class k sit between positions q and q+1 (keeps classes sorted)?"""
    n = t.shape[0]
    nxt = cls[t[q + 1]] if q + 1 < n else closed_gap_cls
    return cls[t[q]] <= k <= nxt




@nb.njit(cache=True, _nrt=False)
def _orient_segments(t, pos, c, seg_lo, seg_hi, n_seg, cost, arg):
    """Exact best orientation of every priority segment (each kept as a path, run
    forwards or backwards), by dynamic programming over the segments: only the edges
    between segments change; cost and arg are (>= n_seg, 2) scratch arrays. Returns
    the gain (0 when no segment turned)."""
    n = t.shape[0]
    if n_seg == 0:
        return 0.0
    INF = 1e308
    # cost[k, o]: best cost of the boundary edges up to segment k ending in orientation o
    for k in range(n_seg):
        cost[k, 0] = cost[k, 1] = INF
        arg[k, 0] = arg[k, 1] = 0
    for o in range(2):
        entry = t[seg_lo[0]] if o == 0 else t[seg_hi[0]]
        cost[0, o] = c[t[seg_lo[0] - 1], entry]
    for k in range(1, n_seg):
        for o in range(2):
            entry = t[seg_lo[k]] if o == 0 else t[seg_hi[k]]
            for p in range(2):
                exit_ = t[seg_hi[k - 1]] if p == 0 else t[seg_lo[k - 1]]
                # nodes between two segments (fixed ones) keep their edges
                if seg_lo[k] != seg_hi[k - 1] + 1:
                    v = cost[k - 1, p] + c[exit_, t[seg_hi[k - 1] + 1]] + c[t[seg_lo[k] - 1], entry]
                else:
                    v = cost[k - 1, p] + c[exit_, entry]
                if v < cost[k, o]:
                    cost[k, o] = v
                    arg[k, o] = p
    last = n_seg - 1
    after = t[(seg_hi[last] + 1) % n]
    best_o, best_v = 0, INF
    for o in range(2):
        exit_ = t[seg_hi[last]] if o == 0 else t[seg_lo[last]]
        v = cost[last, o] + c[exit_, after]
        if v < best_v:
            best_v, best_o = v, o
    # current boundary cost (all forward)
    cur = 0.0
    for k in range(n_seg):
        cur += c[t[seg_lo[k] - 1], t[seg_lo[k]]]
        if k == last or seg_lo[k + 1] != seg_hi[k] + 1:
            cur += c[t[seg_hi[k]], t[(seg_hi[k] + 1) % n]]
    if best_v >= cur - 1e-10:
        return 0.0
    o = best_o
    for k in range(last, -1, -1):
        if o == 1:
            _reverse(t, pos, seg_lo[k], seg_hi[k])
        o = arg[k, o]
    return cur - best_v




@nb.njit(cache=True, _nrt=False, inline="always")
def _rotate_left(t, pos, lo, hi, m):
    """t[lo..hi] rotated left by m places, 0 < m < hi - lo + 1 (pos kept), by three
    reversals: no array copy (see `_move_segment`)."""
    _reverse(t, pos, lo, lo + m - 1)
    _reverse(t, pos, lo + m, hi)
    _reverse(t, pos, lo, hi)


@nb.njit(cache=True, _nrt=False, inline="always")
def _reflect(q, r_lo, r_hi):
    """Position q after positions r_lo..r_hi are reversed (the reversal is its own inverse)."""
    return r_lo + r_hi - q if r_lo <= q <= r_hi else q


@nb.njit(cache=True, _nrt=False, inline="always")
def _vpos(pos, v, r_lo, r_hi):
    """Position of v in the tour with t[r_lo..r_hi] reversed (not applied)."""
    return _reflect(pos[v], r_lo, r_hi)


@nb.njit(cache=True, _nrt=False, inline="always")
def _vnode(t, q, r_lo, r_hi):
    """Node at position q (modulo n) of the tour with t[r_lo..r_hi] reversed."""
    return t[_reflect(q % t.shape[0], r_lo, r_hi)]


@nb.njit(cache=True, _nrt=False, inline="always")  # called per first move: 812 -> 778 ms at N = 1000, same tours
def _lk_second(t, pos, c, cls, nbr, b, dn, g1, r_lo, r_hi, fixed_lo, fixed_hi):
    """Second step of a sequential 3-opt move (Lin and Kernighan 1973, depth 2): the
    tour with t[r_lo..r_hi] reversed (the first 2-opt move, which alone does not gain)
    holds the new edge (b, dn); a second 2-opt move breaks it again, adds (dn, t5) for
    a neighbour t5 of dn while the partial gain g1 - c(dn, t5) stays positive, and
    closes with (b, t6), t6 the tour neighbour of t5 on the side that keeps one cycle.
    Returns (gain of both moves, P, Q: the second reversal t'[P+1..Q]); gain 0: none."""
    n = t.shape[0]
    pb, pd = _vpos(pos, b, r_lo, r_hi), _vpos(pos, dn, r_lo, r_hi)
    d_first = pd == (pb + 1) % n  # b -> dn in the reversed tour, else dn -> b
    for q in range(min(LK_BREADTH, nbr.shape[1])):
        t5 = nbr[dn, q]
        if t5 < 0:
            break
        g2 = g1 - c[dn, t5]
        if g2 <= GAIN_EPS:
            break
        p5 = _vpos(pos, t5, r_lo, r_hi)
        t6 = _vnode(t, p5 - 1 if d_first else p5 + 1, r_lo, r_hi)
        if t5 == b or t6 == b or t6 == dn:
            continue
        gain = g2 + c[t5, t6] - c[b, t6]
        if gain <= GAIN_EPS:
            continue
        # edges (x, succ x) and (y, succ y) broken, x, y at positions P < Q
        px = pb if d_first else pd
        py = p5 - 1 if d_first else p5
        p_lo, p_hi = (px, py) if px < py else (py, px)
        if p_lo < 0 or p_lo + 1 < fixed_lo or p_hi > fixed_hi or p_lo + 1 >= p_hi:
            continue
        if cls[_vnode(t, p_lo + 1, r_lo, r_hi)] != cls[_vnode(t, p_hi, r_lo, r_hi)]:
            continue
        return gain, p_lo, p_hi
    return 0.0, 0, 0


@nb.njit(cache=True, _nrt=False, inline="always")
def _tour_neighbour(t, i, direction):
    """The node after (direction 0) or before (1) position i; -1 before the start (its
    edge from the last position is that node's edge after)."""
    if direction == 1:
        return t[i - 1] if i > 0 else -1
    return t[(i + 1) % t.shape[0]]


@nb.njit(cache=True, _nrt=False, inline="always")  # hot
def _two_opt_span(t, cls, i, j, direction, fixed_lo, fixed_hi):
    """The 2-opt move that joins t[i] to t[j] on side `direction` (0: the edge after
    t[i], 1: the one before) reverses t[p1+1..p2]; dn is the node beside t[j] on that
    side. Returns (dn, p1, p2), p1 = -1 where the reversal would leave the movable
    range or span two priority classes."""
    n = t.shape[0]
    dn = t[(j + 1) % n] if direction == 0 else t[j - 1] if j > 0 else t[n - 1]
    p1, p2 = _reversal_span(i, j, direction == 0)
    if not _reversal_movable(p1, p2, cls[t[p1 + 1]], cls[t[p2]], fixed_lo, fixed_hi):
        return dn, -1, -1
    return dn, p1, p2


@nb.njit(cache=True, _nrt=False, inline="always")
def _reversal_span(i, j, after):
    """The 2-opt move joining the nodes at positions i and j, breaking the edge after
    (after) or before position i, reverses positions p1+1..p2: returns (p1, p2)."""
    if after:
        return (i, j) if j > i else (j, i)
    return (i - 1, j - 1) if j > i else (j - 1, i - 1)


@nb.njit(cache=True, _nrt=False, inline="always")
def _reversal_movable(p1, p2, cls_first, cls_last, fixed_lo, fixed_hi):
    """Whether the reversal of positions p1+1..p2, whose end nodes have the classes
    given, stays inside the movable positions and one priority class."""
    return p1 >= 0 and p1 + 1 >= fixed_lo and p2 <= fixed_hi and p1 + 1 < p2 and cls_first == cls_last


@nb.njit(cache=True, _nrt=False, inline="always")  # hot
def _try_lk3(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi):
    """Sequential 3-opt move with reversals at node a (the `_try_two_opt` move that
    alone loses, completed by `_lk_second`): covers the 3-opt reconnections that
    2-opt, Or-opt and Or-3opt (pure segment insertion) miss. Returns the gain."""
    n = t.shape[0]
    i = pos[a]
    for direction in range(2):
        b = _tour_neighbour(t, i, direction)
        if b < 0:
            continue
        dab = c[a, b]
        for q in range(nbr.shape[1]):
            cc = nbr[a, q]
            if cc < 0 or c[a, cc] >= dab:
                break
            dn, p1, p2 = _two_opt_span(t, cls, i, pos[cc], direction, fixed_lo, fixed_hi)
            if p1 < 0:
                continue
            g1 = dab - c[a, cc] + c[cc, dn]
            gain, P, Q = _lk_second(t, pos, c, cls, nbr, b, dn, g1, p1 + 1, p2, fixed_lo, fixed_hi)
            if gain > GAIN_EPS:
                u, v = t[p1], t[(p2 + 1) % n]
                _reverse(t, pos, p1 + 1, p2)
                x, y = t[P], t[(Q + 1) % n]
                _reverse(t, pos, P + 1, Q)
                _touch(ht, min(p1, P) + 1, max(p2, Q))
                for node in (a, b, cc, dn, u, v, x, y, t[P + 1], t[Q]):
                    _push(queue, inq, ht, node)
                return gain
    return 0.0


# The Lin-Kernighan move `_try_lk_deep`, used with one job class from LK_DEEP_MIN_NODES
# nodes (with classes the boundary kicks need the kicks more than the deeper move:
# three classes, N = 200, 0.15 % in 32 ms against 0.02 % in 40 ms without it). At equal
# time (tsp.default_iterations), 50 instances of N = 200: mean gap to LKH 0.034 ->
# 0.012 %; the 5 of N = 1000: 0.26 -> 0.19 % (issue 15). Measured and rejected: depth
# 6 or 15 (0.033, 0.024 % at N = 200), 1 or 3 first-step alternatives (0.022, 0.026 %),
# at most 5 or 6 candidates for the later steps, a cap on the reversal length, the move
# in place of the 2-opt move, no Or-3opt beside it.
USE_LK_DEEP = True
LK_DEPTH = 10  # 2-opt steps of one chain at most
LK_FIRST = 2  # first-step alternatives (the later steps take the best candidate)
# The search state `ht`: queue head, tail, the touched range lo, hi (4), then the
# chain's reversals (2 per step) and its added edges (2 per step)
LK_REVERSALS = 4
LK_ADDED = LK_REVERSALS + 2 * LK_DEPTH
# The LK3 step `_try_lk3_deep` (closed tours of one class, from tsp_settings.LK3_STEP_MIN_NODES
# nodes, in place of `_try_lk_deep`), measured at equal time (issue 15): N = 1000, 11 instances,
# depth 5, 8, 12, 16, 50: 0.126, 0.129, 0.036, 0.063, 0.046 % above the best seen; 5 candidates
# per level instead of 6: 0.118 %; the step before 2-opt (as fast_tsp): twice the time per kick
USE_LK3_DEEP = True
LK3_DEPTH = 12  # levels (sequential 3-opt moves) of one step at most
# then in `ht` the LK3 step's flips (2 per flip, 3 flips per level), its added and
# removed edges (2 per edge, 3 edges per level), and its breadth (`_lk3_level`)
LK3_FLIPS = LK_ADDED + 2 * LK_DEPTH
LK3_ADDED = LK3_FLIPS + 6 * LK3_DEPTH
LK3_REMOVED = LK3_ADDED + 6 * LK3_DEPTH
LK3_BREADTH_AT = LK3_REMOVED + 6 * LK3_DEPTH
SEARCH_STATE_LEN = LK3_BREADTH_AT + 1


@nb.njit(cache=True, _nrt=False, inline="always")
def _chain_pos(pos, v, ht, depth):
    """Position of node v in the tour after the chain's first `depth` reversals
    (recorded in ht, not applied): the steps are tried on this virtual tour, which
    costs O(depth) per look-up where applying and undoing a reversal costs O(n)
    (they took most of the ILS time at N = 1000, perf)."""
    q = pos[v]
    for k in range(depth):
        q = _reflect(q, ht[LK_REVERSALS + 2 * k], ht[LK_REVERSALS + 2 * k + 1])
    return q


@nb.njit(cache=True, _nrt=False, inline="always")
def _chain_node(t, q, ht, depth):
    """Node at position q (modulo n) of the virtual tour of `_chain_pos`."""
    q = q % t.shape[0]
    for k in range(depth - 1, -1, -1):
        q = _reflect(q, ht[LK_REVERSALS + 2 * k], ht[LK_REVERSALS + 2 * k + 1])
    return t[q]


@nb.njit(cache=True, _nrt=False, inline="always")
def _has_edge(ht, at, count, u, v):
    """Whether the edge (u, v) is among the `count` edges listed in ht from `at`."""
    for k in range(count):
        x, y = ht[at + 2 * k], ht[at + 2 * k + 1]
        if x == u and y == v or x == v and y == u:
            return True
    return False


@nb.njit(cache=True, _nrt=False, inline="always")
def _chain_added(ht, depth, u, v):
    """Whether the chain's first `depth` steps added the edge (u, v)."""
    return _has_edge(ht, LK_ADDED, depth, u, v)


@nb.njit(cache=True, _nrt=False, inline="always")
def _lk_step(t, pos, c, cls, nbr, t1, t2, g, ht, depth, fixed_lo, fixed_hi, only_q):
    """Next 2-opt step of a `_try_lk_deep` chain from the edge (t1, t2) of the virtual
    tour after `depth` steps: add (t2, t3) for a neighbour t3 of t2 while the partial
    gain g - c(t2, t3) stays positive, remove (t3, t4), t4 beside t3 on the side that
    keeps one cycle, never an edge this chain added; the largest c(t3, t4) - c(t2, t3)
    wins (lookahead). only_q >= 0: only candidate only_q. Returns (t3, or -1 for none,
    t4, p1, p2), the step being the reversal of positions p1+1..p2 of that tour."""
    i = _chain_pos(pos, t2, ht, depth)
    after = _chain_node(t, i + 1, ht, depth) == t1  # t1 follows t2
    best, b3, b4, b1, b2 = -1e300, -1, -1, 0, 0
    q_lo, q_hi = (only_q, only_q + 1) if only_q >= 0 else (0, nbr.shape[1])
    for q in range(q_lo, q_hi):
        t3 = nbr[t2, q]
        if t3 < 0 or g - c[t2, t3] <= GAIN_EPS:  # sorted lists: no later candidate gains
            break
        if t3 == t1:
            continue
        j = _chain_pos(pos, t3, ht, depth)
        t4 = _chain_node(t, j + 1 if after else j - 1, ht, depth)
        p1, p2 = _reversal_span(i, j, after)
        # the reversed stretch's end nodes, known without a look-up: t1..t3 or t4..t2
        # (t1 after t2), t2..t4 or t3..t1 (before)
        e1, e2 = ((t1, t3) if j > i else (t4, t2)) if after else ((t2, t4) if j > i else (t3, t1))
        if t4 == t2 or not _reversal_movable(p1, p2, cls[e1], cls[e2], fixed_lo, fixed_hi):
            continue
        val = c[t3, t4] - c[t2, t3]
        if val > best and not _chain_added(ht, depth, t3, t4):
            best, b3, b4, b1, b2 = val, t3, t4, p1, p2
    return b3, b4, b1, b2


@nb.njit(cache=True, _nrt=False)
def _lk_chain(a, t2, first, t, pos, c, cls, nbr, ht, fixed_lo, fixed_hi):
    """One chain of `_try_lk_deep` from the tour edge (a, t2), its first step through
    candidate `first`: the steps are chosen on the virtual tour (`_chain_pos`), then
    those up to the best closed tour applied. Returns (gain, steps kept, the last t4
    kept)."""
    g, depth, best_gain, best_depth, best_t4 = c[a, t2], 0, 0.0, 0, -1
    while depth < LK_DEPTH:
        t3, t4, p1, p2 = _lk_step(t, pos, c, cls, nbr, a, t2, g, ht, depth, fixed_lo, fixed_hi,
                                  first if depth == 0 else -1)
        if t3 < 0:
            break
        g += c[t3, t4] - c[t2, t3]
        ht[LK_REVERSALS + 2 * depth], ht[LK_REVERSALS + 2 * depth + 1] = p1 + 1, p2
        ht[LK_ADDED + 2 * depth], ht[LK_ADDED + 2 * depth + 1] = t2, t3
        depth += 1
        closed_gain = g - c[t4, a]  # the tour closed by the edge (t4, a)
        if closed_gain > best_gain + GAIN_EPS:
            best_gain, best_depth, best_t4 = closed_gain, depth, t4
        t2 = t4
    for k in range(best_depth):
        _reverse(t, pos, ht[LK_REVERSALS + 2 * k], ht[LK_REVERSALS + 2 * k + 1])
    return best_gain, best_depth, best_t4


@nb.njit(cache=True, _nrt=False)
def _try_lk_deep(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi):
    """Lin-Kernighan move at t1 = a (Lin and Kernighan 1973, as a chain of 2-opt moves,
    Johnson and McGeoch 1997): each step breaks the edge (t1, t2) that the previous one
    made, joins t2 to a near t3 and breaks (t3, t4), up to LK_DEPTH steps while the
    partial gain lasts, and the chain is cut back to its best closed tour. The first
    step tries LK_FIRST candidates, on both tour edges of a; the reversals stay inside
    one priority class and the movable positions. `ht` must be SEARCH_STATE_LEN long.
    Returns the gain (0: the tour unchanged)."""
    n = t.shape[0]
    i = pos[a]
    for direction in range(2):
        t2 = _tour_neighbour(t, i, direction)
        if t2 < 0:
            continue
        for first in range(min(LK_FIRST, nbr.shape[1])):
            t3 = nbr[t2, first]
            if t3 < 0 or c[a, t2] - c[t2, t3] <= GAIN_EPS:  # sorted lists: no later one gains
                break
            gain, steps, last_t4 = _lk_chain(a, t2, first, t, pos, c, cls, nbr, ht, fixed_lo, fixed_hi)
            if steps > 0:
                _push(queue, inq, ht, a)
                _push(queue, inq, ht, last_t4)
                for k in range(steps):  # the other nodes whose tour edges changed
                    _touch(ht, ht[LK_REVERSALS + 2 * k], ht[LK_REVERSALS + 2 * k + 1])
                    _push(queue, inq, ht, ht[LK_ADDED + 2 * k])
                    _push(queue, inq, ht, ht[LK_ADDED + 2 * k + 1])
                return gain
    return 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def _next(t, pos, v, fwd):
    """The tour neighbour of v after it (fwd) or before it, cyclically."""
    n = t.shape[0]
    p = pos[v]
    if fwd:
        return t[p + 1] if p + 1 < n else t[0]
    return t[p - 1] if p > 0 else t[n - 1]


@nb.njit(cache=True, _nrt=False, inline="always")
def _on_path(pos, a, x, b, fwd):
    """Whether x lies on the tour path from a to b (both included) walked forwards
    (fwd) or backwards. Comparisons only: a modulo by the run-time n is an integer
    division, and this runs per LK3 candidate (N = 1000: 5 % of the solve, the same tours)."""
    lo, hi = (pos[a], pos[b]) if fwd else (pos[b], pos[a])
    if lo <= hi:
        return lo <= pos[x] <= hi
    return pos[x] >= lo or pos[x] <= hi


@nb.njit(cache=True, _nrt=False, inline="always")
def _flip(t, pos, a, b, c, d):
    """2-opt move of a closed tour with its start fixed at position 0: the tour edges
    (a, b) and (c, d), b after a and d after c in one direction, become (a, c) and
    (b, d). Reverses the path b..c or the path d..a, whichever avoids position 0;
    returns the positions reversed."""
    if _next(t, pos, a, True) == b:  # forwards: a b .. c d
        s, e = pos[b], pos[c]
        if not 1 <= s <= e:
            s, e = pos[d], pos[a]
    else:  # backwards: d c .. b a, i.e. forwards b a .. d c
        s, e = pos[a], pos[d]
        if not 1 <= s <= e:
            s, e = pos[c], pos[b]
    _reverse(t, pos, s, e)
    return s, e


@nb.njit(cache=True, _nrt=False, inline="always")
def _list_edge(ht, at, count, u, v):
    ht[at + 2 * count], ht[at + 2 * count + 1] = u, v
    return count + 1


@nb.njit(cache=True, _nrt=False, inline="always")
def _lk3_tabu(ht, n_add, n_rem, t2, t3, t4, t5, t6):
    """Whether a `_lk3_level` move adds an edge that the step removed or removes one it
    added: (t2, t3) and (t4, t5) added, (t3, t4) and (t5, t6) removed (t5 < 0: a 2-opt
    move, without them)."""
    if _has_edge(ht, LK3_REMOVED, n_rem, t2, t3) or _has_edge(ht, LK3_ADDED, n_add, t3, t4):
        return True
    return t5 >= 0 and (_has_edge(ht, LK3_REMOVED, n_rem, t4, t5) or _has_edge(ht, LK3_ADDED, n_add, t5, t6))


@nb.njit(cache=True, _nrt=False)
def _lk3_level(t, pos, c, nbr, t1, t2, g0, ht, n_add, n_rem):
    """One level of `_try_lk3_deep`: the open edge (t1, t2) (a tour edge counted as
    removed, g0 the gain so far) and every sequential 3-opt move from it (Lin and
    Kernighan 1973; LKH's basis move, Helsgaun 2000, of depth 3): add (t2, t3), t3 a
    candidate of t2, remove (t3, t4), t4 either tour neighbour of t3, add (t4, t5),
    t5 a candidate of t4, remove (t5, t6) with t6 the neighbour of t5 that keeps
    one cycle; the partial gains stay positive, no removed edge is added and no
    added edge removed. A move that closes the tour with a gain (with (t4, t1) as a
    2-opt move, or (t6, t1)) is returned at once; else the one of largest open gain
    g4 that a next level could still extend (g4 above t6's nearest candidate).
    Returns (case, closes, t3, t4, t5, t6, gain): case 0 none, 1 the 2-opt move,
    2 two 2-opt moves (t4 before t3), 3 the pure segment swap, 4 both segments
    reversed (t4 after t3); gain is the closed gain, or g4 when it does not close.
    The tabu lists are scanned only for a move about to be returned or kept (`_lk3_tabu`),
    not per candidate: the same moves, and the scans took a fifth of the level's time.
    The closing costs are read as c[t1, x] (costs are symmetric): row t1 stays in the
    cache for the whole level, where c[x, t1] read a new row per x (N = 1000, both
    changes: 8 % of the solve, the same tours; issue 15)."""
    fwd = _next(t, pos, t1, True) == t2  # walking t1 -> t2 forwards
    best = (0, False, -1, -1, -1, -1, -1e300)
    # the solve's alpha width (`_alpha_width`, set by `_ils_core`; 0: ALPHA_CANDIDATES), also
    # on the first local search's longer nearest lists
    m = min(ht[LK3_BREADTH_AT] if ht[LK3_BREADTH_AT] > 0 else ALPHA_CANDIDATES, nbr.shape[1])
    for q3 in range(m):
        t3 = nbr[t2, q3]
        if t3 < 0:
            break
        g1 = g0 - c[t2, t3]
        if g1 <= GAIN_EPS:  # costs sorted: no later candidate gains
            break
        if t3 == t1 or t3 == _next(t, pos, t2, fwd):
            continue
        for after in (False, True):
            t4 = _next(t, pos, t3, fwd if after else not fwd)
            g2 = g1 + c[t3, t4]
            if not after and g2 - c[t1, t4] > GAIN_EPS and not _lk3_tabu(ht, n_add, n_rem, t2, t3, t4, -1, -1):
                return (1, True, t3, t4, -1, -1, g2 - c[t1, t4])
            p4 = _next(t, pos, t4, not fwd)  # before t4: after the first move t4's other neighbour
            for q5 in range(m):
                t5 = nbr[t4, q5]
                if t5 < 0:
                    break
                g3 = g2 - c[t4, t5]
                if g3 <= GAIN_EPS:
                    break
                if t5 == t3 or t5 == t1:
                    continue
                if not after:  # t1 t2 .. t4 t3: the move t1 t4 .. t2 t3 first
                    if t5 == p4:
                        continue
                    inside = _on_path(pos, t2, t5, t4, fwd)
                    t6a = _next(t, pos, t5, fwd if inside else not fwd)
                    t6b = -1
                else:  # t1 t2 .. t3 t4: t5 on t2 .. t3, either neighbour there
                    if not _on_path(pos, t2, t5, t3, fwd):
                        continue
                    t6a = _next(t, pos, t5, fwd) if t5 != t3 else -1
                    t6b = _next(t, pos, t5, not fwd) if t5 != t2 else -1
                for k in range(2):
                    t6 = t6a if k == 0 else t6b
                    if t6 < 0:
                        continue
                    case = 2 if not after else 3 if k == 0 else 4
                    g4 = g3 + c[t5, t6]
                    if g4 - c[t1, t6] > GAIN_EPS:
                        if not _lk3_tabu(ht, n_add, n_rem, t2, t3, t4, t5, t6):
                            return (case, True, t3, t4, t5, t6, g4 - c[t1, t6])
                    elif (g4 > best[6] and g4 - c[t6, nbr[t6, 0]] > GAIN_EPS
                          and not _lk3_tabu(ht, n_add, n_rem, t2, t3, t4, t5, t6)):
                        best = (case, False, t3, t4, t5, t6, g4)
    return best


@nb.njit(cache=True, _nrt=False, inline="always")
def _lk3_record_flip(t, pos, ht, n_flip, a, b, cc, d):
    s, e = _flip(t, pos, a, b, cc, d)
    ht[LK3_FLIPS + 2 * n_flip], ht[LK3_FLIPS + 2 * n_flip + 1] = s, e
    return n_flip + 1


@nb.njit(cache=True, _nrt=False)
def _lk3_apply(t, pos, ht, n_flip, case, t1, t2, t3, t4, t5, t6):
    """Make a `_lk3_level` move with 2-opt flips (recorded for the undo): t1's new
    neighbour is t4 (case 1) or t6. Returns the flip count."""
    if case <= 2:  # t1 t2 .. t4 t3 -> t1 t4 .. t2 t3
        n_flip = _lk3_record_flip(t, pos, ht, n_flip, t1, t2, t4, t3)
        if case == 2:  # t6 before t5 now
            n_flip = _lk3_record_flip(t, pos, ht, n_flip, t1, t4, t6, t5)
    elif case == 3:  # t1 [t2..t5][t6..t3] t4 -> t1 [t6..t3][t2..t5] t4
        n_flip = _lk3_record_flip(t, pos, ht, n_flip, t1, t2, t3, t4)  # t1 t3..t6 t5..t2 t4
        n_flip = _lk3_record_flip(t, pos, ht, n_flip, t1, t3, t6, t5)  # t1 t6..t3 t5..t2 t4
        n_flip = _lk3_record_flip(t, pos, ht, n_flip, t3, t5, t2, t4)
    else:  # t1 [t2..t6][t5..t3] t4 -> t1 [t6..t2][t3..t5] t4
        n_flip = _lk3_record_flip(t, pos, ht, n_flip, t1, t2, t6, t5)  # t1 t6..t2 t5..t3 t4
        n_flip = _lk3_record_flip(t, pos, ht, n_flip, t2, t5, t3, t4)
    return n_flip


@nb.njit(cache=True, _nrt=False)
def _try_lk3_deep(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi):
    """Lin-Kernighan step whose basis move is a sequential 3-opt move (LKH's, Helsgaun
    2000; fast_tsp's `lk3_from`, from its documentation): from t1 = a and each tour
    neighbour t2, up to LK3_DEPTH levels of `_lk3_level`, each applied to the tour,
    until one closes with a gain; a step that finds none is undone. Closed tours of
    one class only (the start stays at position 0; fixed_lo, fixed_hi, cls unused).
    `ht` must be SEARCH_STATE_LEN long. Returns the gain (0: the tour unchanged)."""
    n = t.shape[0]
    for direction in range(2):
        t2 = _next(t, pos, a, direction == 0)
        g, n_flip, n_add, n_rem = c[a, t2], 0, 0, 0
        for _ in range(LK3_DEPTH):
            n_rem = _list_edge(ht, LK3_REMOVED, n_rem, a, t2)
            case, closes, t3, t4, t5, t6, val = _lk3_level(t, pos, c, nbr, a, t2, g, ht, n_add, n_rem)
            if case == 0:
                break
            n_flip = _lk3_apply(t, pos, ht, n_flip, case, a, t2, t3, t4, t5, t6)
            n_add = _list_edge(ht, LK3_ADDED, n_add, t2, t3)
            n_rem = _list_edge(ht, LK3_REMOVED, n_rem, t3, t4)
            if case > 1:
                n_add = _list_edge(ht, LK3_ADDED, n_add, t4, t5)
                n_rem = _list_edge(ht, LK3_REMOVED, n_rem, t5, t6)
            if closes:
                for k in range(n_flip):
                    _touch(ht, ht[LK3_FLIPS + 2 * k], ht[LK3_FLIPS + 2 * k + 1])
                for k in range(2 * n_rem):  # the ends of every changed edge
                    _push(queue, inq, ht, ht[LK3_REMOVED + k])
                return val
            g, t2 = val, t6
        for k in range(n_flip - 1, -1, -1):
            _reverse(t, pos, ht[LK3_FLIPS + 2 * k], ht[LK3_FLIPS + 2 * k + 1])
    return 0.0


@nb.njit(cache=True, _nrt=False, inline="always")  # hot: a call per node costs ~2x
def _try_or3opt(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi):
    """Segment insertion of any length (the pure sequential 3-opt move, "or-3opt"):
    with i = pos[a] and cuts after positions i < j < k, swap S1 = t[i+1..j] and
    S2 = t[j+1..k]: edges (a, t[j+1]), (t[k], t[i+1]), (t[j], t[k+1]) replace the
    three cut ones. t[j+1] is a neighbour of a, t[k] a neighbour of t[i+1], and both
    partial gains must stay positive (Lin and Kernighan's rule); returns the gain."""
    n = t.shape[0]
    i = pos[a]
    if i + 1 < fixed_lo or i + 1 > fixed_hi:
        return 0.0
    sa = t[i + 1]
    d1 = c[a, sa]
    k_cls = cls[sa]
    for q1 in range(nbr.shape[1]):
        c1 = nbr[a, q1]
        if c1 < 0:
            break
        g1 = d1 - c[a, c1]
        if g1 <= GAIN_EPS:
            break
        j1 = pos[c1]  # = j + 1
        if j1 <= i + 1 or j1 > fixed_hi or cls[c1] != k_cls:
            continue
        pc1 = t[j1 - 1]
        g1 += c[pc1, c1]
        for q2 in range(nbr.shape[1]):
            c2 = nbr[sa, q2]
            if c2 < 0:
                break
            g2 = g1 - c[c2, sa]
            if g2 <= GAIN_EPS:
                break
            kk = pos[c2]
            if kk < j1 or kk > fixed_hi or cls[c2] != k_cls:
                continue
            nk = t[(kk + 1) % n]
            gain = g2 + c[c2, nk] - c[pc1, nk]
            if gain > GAIN_EPS:
                _rotate_left(t, pos, i + 1, kk, j1 - i - 1)
                _touch(ht, i + 1, kk)
                for node in (a, sa, pc1, c1, c2, nk):
                    _push(queue, inq, ht, node)
                return gain
    return 0.0


@nb.njit(cache=True, _nrt=False, inline="always")  # hot: a call per node costs ~2x
def _try_two_opt(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi):
    """First improving 2-opt move at node a, on either of its tour edges: the new edge
    goes to a neighbour-list candidate, the reversal stays inside one priority
    segment. Returns the gain (0 when no move was made)."""
    n = t.shape[0]
    i = pos[a]
    for direction in range(2):
        b = _tour_neighbour(t, i, direction)
        if b < 0:
            continue
        dab = c[a, b]
        for q in range(nbr.shape[1]):
            cc = nbr[a, q]
            if cc < 0 or c[a, cc] >= dab:  # sorted lists: no later candidate can gain
                break
            dn, p1, p2 = _two_opt_span(t, cls, i, pos[cc], direction, fixed_lo, fixed_hi)
            if p1 < 0:
                continue
            gain = dab + c[cc, dn] - c[a, cc] - c[b, dn]
            if gain > GAIN_EPS:
                u, v, w, x = t[p1], t[(p2 + 1) % n], t[p1 + 1], t[p2]
                _reverse(t, pos, p1 + 1, p2)
                _touch(ht, p1 + 1, p2)
                _push(queue, inq, ht, u)
                _push(queue, inq, ht, v)
                _push(queue, inq, ht, w)
                _push(queue, inq, ht, x)
                return gain
    return 0.0


@nb.njit(cache=True, _nrt=False, inline="always")  # hot: a call per node costs ~2x
def _try_or_opt(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi):
    """Or-opt at node a: a segment t[s..e] of 1..OR_OPT_MAX nodes of one class that
    starts or ends at a moves, reversed or not, to the first gap beside a neighbour of
    one of its end nodes where it shortens the tour. Returns the gain (0: no move). (One function:
    numba does not inline calls, and a call per segment costs ~2x here.)"""
    n = t.shape[0]
    i = pos[a]
    for L in range(1, OR_OPT_MAX + 1):
        for side in range(2):
            if side == 1 and L == 1:  # the one-node segment of side 0 again
                continue
            s, e = (i, i + L - 1) if side == 0 else (i - L + 1, i)
            if s < fixed_lo or e > fixed_hi or s < 1 or cls[t[e]] != cls[t[s]]:
                continue
            k, s0, e0, pv, nx = cls[t[s]], t[s], t[e], t[s - 1], t[(e + 1) % n]
            remove_gain = c[pv, s0] + c[e0, nx] - c[pv, nx]
            if remove_gain <= GAIN_EPS:
                continue
            for end in range(2 if L > 1 else 1):  # candidates of s0, then of e0 (for one node the same moves)
                anchor = s0 if end == 0 else e0
                for q in range(nbr.shape[1]):
                    cc = nbr[anchor, q]
                    if cc < 0 or c[anchor, cc] >= remove_gain:  # sorted lists
                        break
                    jc = pos[cc]
                    if s <= jc <= e:
                        continue
                    for opt in range(2):  # the gap beside cc whose orientation makes edge (cc, anchor)
                        gq = (jc if opt == 0 else jc - 1) if end == 0 else (jc - 1 if opt == 0 else jc)
                        gq = n - 1 if gq < 0 else gq  # the gap before the start is the wrap gap
                        if s - 1 <= gq <= e or gq + 1 < fixed_lo or gq > fixed_hi + (1 if fixed_hi == n - 1 else 0):
                            continue
                        if not _gap_ok(t, cls, gq, k, 1 << 40):
                            continue
                        u, v = t[gq], t[(gq + 1) % n]
                        add = c[u, e0] + c[s0, v] - c[u, v] if opt == 1 else c[u, s0] + c[e0, v] - c[u, v]
                        gain = remove_gain - add
                        if gain > GAIN_EPS:
                            _move_segment(t, pos, s, e, gq, opt == 1)
                            _touch(ht, min(s, gq + 1), max(e, gq))
                            _push(queue, inq, ht, pv)
                            _push(queue, inq, ht, nx)
                            _push(queue, inq, ht, u)
                            _push(queue, inq, ht, v)
                            _push(queue, inq, ht, s0)
                            _push(queue, inq, ht, e0)
                            return gain
    return 0.0


@nb.njit(cache=True, _nrt=False, inline="always")
def _boundary_cuts(a, w, pos, cls, seg_end, fixed_hi):
    """For a node a and a node w of an adjacent class, u the one of class k and v the
    one of class k + 1: positions i = pos[u], b (the end of class k) and j = pos[v]
    of a boundary move (`_try_boundary`); i < 0 when there is none (w of the own
    class, a fixed position, nothing to change). u may be the start (i = b = 0)."""
    if cls[w] == cls[a] + 1:
        u, v = a, w
    elif cls[w] == cls[a] - 1:
        u, v = w, a
    else:
        return -1, 0, 0
    i, j = pos[u], pos[v]
    b = seg_end[i]
    if (i < 1 and u != 0) or j > fixed_hi or j <= b or (i == b and j == b + 1):
        return -1, 0, 0
    return i, b, j


@nb.njit(cache=True, _nrt=False, inline="always")
def _boundary_gain(t, c, i, b, j):
    n = t.shape[0]
    pu, u, tb, tb1, v, sv = t[i - 1], t[i], t[b], t[b + 1], t[j], t[(j + 1) % n]
    return c[pu, u] + c[tb, tb1] + c[v, sv] - c[pu, tb] - c[u, v] - c[tb1, sv]


@nb.njit(cache=True, _nrt=False)
def _boundary_apply(t, pos, i, b, j, queue, inq, ht):
    n = t.shape[0]
    _reverse(t, pos, i, b)
    _reverse(t, pos, b + 1, j)
    _touch(ht, max(i, 1), j)
    _push_all(queue, inq, ht, t, (i - 1 + n, i, b, b + 1, j, j + 1))


@nb.njit(cache=True, _nrt=False, inline="always")
def _try_boundary(a, t, pos, c, cls, nbr, seg_end, queue, inq, ht, fixed_lo, fixed_hi):
    """Move a class boundary: for a node u of class k and v of class k + 1 (a and a
    neighbour of the adjacent class, either way round), reverse the end t[i..b] of
    u's priority segment and the start t[b+1..j] of v's, so that the segment of k
    ends at u and that of k + 1 starts at v: edges (t[i-1], t[b]), (u, v),
    (t[b+1], t[j+1]) replace (t[i-1], u), (t[b], t[b+1]), (v, t[j+1]). Two 2-opt
    moves, one per segment, of which the first alone may lose (the sequential 3-opt
    step a 2-opt search misses; issue 15). Returns the gain."""
    for q in range(nbr.shape[1]):
        w = nbr[a, q]
        if w < 0:
            break
        i, b, j = _boundary_cuts(a, w, pos, cls, seg_end, fixed_hi)
        if i < fixed_lo:
            continue
        gain = _boundary_gain(t, c, i, b, j)
        if gain > GAIN_EPS:
            _boundary_apply(t, pos, i, b, j, queue, inq, ht)
            return gain
    return 0.0


@nb.njit(cache=True, _nrt=False)
def _boundary_kick(t, pos, c, cls, nbr, seg_end, cand, fixed_hi, queue, inq, ht):
    """A random class boundary moved to a random pair of near nodes of adjacent
    classes (the move of `_try_boundary` made whatever it costs): the ends of the
    class paths are a global choice that kicks inside one segment rarely change.
    Returns (kicked, cost change)."""
    best, bi, bb, bj, found = 0.0, -1, 0, 0, 0
    for _ in range(4 * BOUNDARY_DRAWS):
        a = t[cand[np.random.randint(0, cand.size)]]
        w = nbr[a, np.random.randint(0, nbr.shape[1])]
        if w < 0:
            continue
        i, b, j = _boundary_cuts(a, w, pos, cls, seg_end, fixed_hi)
        if i < 0:
            continue
        delta = -_boundary_gain(t, c, i, b, j)
        if bi < 0 or delta < best:
            best, bi, bb, bj = delta, i, b, j
        found += 1
        if found == BOUNDARY_DRAWS:
            break
    if bi < 0:
        return False, 0.0
    _boundary_apply(t, pos, bi, bb, bj, queue, inq, ht)
    return True, best


@nb.njit(cache=True)
def _other_class(nbr, cls):
    """Each node's candidates of another class than its own, in nbr's order, -1
    padded: the only ones a class-boundary move can use (`_try_boundary` on these
    instead of all of nbr: the same moves, three classes at N = 200 13 % faster)."""
    n, k = nbr.shape
    out = np.full((n, k), -1, np.int64)
    for a in range(n):
        m = 0
        for q in range(k):
            w = nbr[a, q]
            if w < 0:
                break
            if cls[w] != cls[a]:
                out[a, m] = w
                m += 1
    return out


@nb.njit(cache=True, _nrt=False)
def _local_search(t, pos, c, cls, nbr, other, seg_end, queue, inq, ht, fixed_lo, fixed_hi):
    """2-opt, Or-opt, Or-3opt, and with one class from LK_DEEP_MIN_NODES nodes the
    Lin-Kernighan move (with classes from LK3_MIN_NODES the sequential 3-opt move and
    always the class-boundary move) inside priority segments, neighbour lists, don't-look
    bits (the queue holds the nodes whose edges changed). Moves never touch positions
    < fixed_lo or > fixed_hi. Returns the total gain. The Lin-Kernighan move runs only
    with an `ht` of SEARCH_STATE_LEN (its scratch)."""
    n = t.shape[0]
    # boundary moves only where two job classes meet (with one, the 2-opt move covers
    # the start's edges): spares a scan of every node's neighbour list
    one_class = _one_class(t, cls, fixed_hi)
    use_boundary = USE_BOUNDARY and not one_class
    long_state = ht.shape[0] >= SEARCH_STATE_LEN
    use_lk3_deep = (USE_LK3_DEEP and one_class and n >= LK3_STEP_MIN_NODES and fixed_lo == 1 and fixed_hi == n - 1
                    and long_state)
    use_deep = USE_LK_DEEP and one_class and n >= LK_DEEP_MIN_NODES and long_state and not use_lk3_deep
    use_lk3 = USE_LK3 and n >= LK3_MIN_NODES and not use_deep
    total = 0.0
    budget = LS_MOVES_PER_NODE * n
    while ht[0] < ht[1] and budget > 0:
        a = queue[ht[0] % n]
        ht[0] += 1
        inq[a] = False
        while budget > 0:
            budget -= 1
            g = _try_two_opt(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0:
                g = _try_or_opt(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0 and USE_OR3OPT:
                g = _try_or3opt(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0 and use_lk3_deep:
                g = _try_lk3_deep(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0 and use_deep:
                g = _try_lk_deep(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0 and use_lk3:
                g = _try_lk3(a, t, pos, c, cls, nbr, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0 and use_boundary:
                g = _try_boundary(a, t, pos, c, cls, other, seg_end, queue, inq, ht, fixed_lo, fixed_hi)
            if g == 0.0:
                break
            total += g
    return total


@nb.njit(cache=True, _nrt=False, inline="always")
def _one_class(t, cls, fixed_hi):
    """Whether the movable jobs t[1..fixed_hi] are of one class (t is sorted by class:
    its first and last movable job's; never the node numbers')."""
    return fixed_hi <= 1 or cls[t[1]] == cls[t[fixed_hi]]


@nb.njit(cache=True, _nrt=False, inline="always")
def _push_all(queue, inq, ht, t, positions):
    """Queue the nodes at `positions` (taken modulo n)."""
    n = t.shape[0]
    for p in positions:
        _push(queue, inq, ht, t[p % n])


@nb.njit(cache=True)
def _nearest_neighbour_start(c, cls):
    """Nearest-neighbour tour from node 0, class by class (most urgent first)."""
    n = c.shape[0]
    t = np.empty(n, np.int64)
    used = np.zeros(n, np.bool_)
    t[0] = 0
    used[0] = True
    for p in range(1, n):
        kmin = 1 << 40
        for v in range(n):
            if not used[v] and cls[v] < kmin:
                kmin = cls[v]
        best, bv = np.inf, -1
        for v in range(n):
            if not used[v] and cls[v] == kmin and (bv < 0 or c[t[p - 1], v] < best):
                best, bv = c[t[p - 1], v], v
        t[p] = bv
        used[bv] = True
    return t


@nb.njit(cache=True)
def _movable_segments(cls, t, fixed_hi):
    """Positions that a kick may start at (inside a priority segment of >= 2 nodes),
    and the movable priority segments [seg_lo, seg_hi] in tour order."""
    n = t.shape[0]
    lo, hi = _seg_bounds(cls, t)
    cand = np.empty(n, np.int64)
    seg_lo = np.empty(n, np.int64)
    seg_hi = np.empty(n, np.int64)
    n_c = n_seg = 0
    for p in range(1, fixed_hi + 1):
        if hi[p] - lo[p] >= 1:
            cand[n_c] = p
            n_c += 1
            if lo[p] == p:
                seg_lo[n_seg], seg_hi[n_seg] = lo[p], hi[p]
                n_seg += 1
    return lo, hi, cand[:n_c], seg_lo[:n_seg], seg_hi[:n_seg]


@nb.njit(cache=True, _nrt=False)
def _draw_stretch(a, b, kick_len):
    """A random stretch t[x..z-1] inside [a, b] cut at y = x + l1 (the three cuts of a
    segment swap); x < 0 when the draw does not fit."""
    span = b - a + 1
    wmax = min(span, kick_len)
    x = a + np.random.randint(0, span - 1)
    l1 = 1 + np.random.randint(0, max(1, min(wmax // 2, b - x)))
    y = x + l1
    if y > b:
        return -1, 0, 0
    l2 = 1 + np.random.randint(0, max(1, min(wmax // 2, b - y + 1)))
    return x, l1, min(y + l2, b + 1)


@nb.njit(cache=True, _nrt=False)
def _segment_swap(t, pos, x, l1, z, queue, inq, ht):
    """A B C D -> A C B D: t[x..z-1] rotated left by l1 (three edges change: an
    Or-3opt move, which the local search may take straight back)."""
    m = z - x
    _rotate_left(t, pos, x, z - 1, l1)
    _push_all(queue, inq, ht, t, (x - 1, x, z - 1, z, x + m - l1 - 1, x + m - l1))


@nb.njit(cache=True, _nrt=False)
def _reverse_kick(t, pos, x, z, a, b, seg_lo, seg_hi, queue, inq, ht):
    """Reverse t[x..z-1], the whole priority segment [a, b] or a run of whole
    segments: with classes the best tour may run a segment the other way, which no
    improving 2-opt move reaches when the neighbouring segments must turn too."""
    n_seg = seg_lo.shape[0]
    u = np.random.random()
    if u < 0.3 and n_seg > 1:
        s1 = np.random.randint(0, n_seg)
        s2 = s1 + np.random.randint(0, n_seg - s1)
        for q in range(s1, s2 + 1):
            _reverse(t, pos, seg_lo[q], seg_hi[q])
            _push_all(queue, inq, ht, t, (seg_lo[q] - 1, seg_lo[q], seg_hi[q], seg_hi[q] + 1))
        return
    if u < 0.5:
        x, z = a, b + 1
    _reverse(t, pos, x, z - 1)
    _push_all(queue, inq, ht, t, (x - 1, x, z - 1, z))


@nb.njit(cache=True, _nrt=False)
def _draw_bridge(a, b, kick_len, local):
    """Cuts x < y < w < z of a double bridge inside [a, b]; `local` (one job class, no
    kick_len given): three adjacent blocks of 1..SEGMENT_KICK_MAX nodes (at most a
    third of [a, b] each) at a random place (the kick and its repair stay local, and
    the blocks can still move a cluster), except one draw in GLOBAL_KICK_ONE_IN and
    where [a, b] is too short for the blocks, which take `_draw_bridge_anywhere`. With classes the local blocks did
    worse (three classes, N = 1000, 11 instances: 0.06 -> 0.16 % above the best seen)."""
    if local and kick_len >= 1 << 30 and np.random.randint(0, GLOBAL_KICK_ONE_IN) != 0:
        top = max(1, min(SEGMENT_KICK_MAX, (b - a + 1) // 3))  # blocks that fit: N = 200, 80 instances x 2
        l1 = 1 + np.random.randint(0, top)  # seeds at equal time: 0.0275 -> 0.0208 % above the best seen
        l2 = 1 + np.random.randint(0, top)
        m = l1 + l2 + 1 + np.random.randint(0, top)
        if m <= b - a + 1:
            x = a + np.random.randint(0, b - a + 2 - m)
            return x, x + l1, x + l1 + l2, x + m
    return _draw_bridge_anywhere(a, b, kick_len)


@nb.njit(cache=True, _nrt=False)
def _draw_bridge_anywhere(a, b, kick_len):
    """Cuts x < y < w < z of a double bridge inside [a, b]: three blocks of
    total length m <= kick_len at a random place; x < 0 when [a, b] is too short."""
    span = b - a + 1
    top = min(span, kick_len)
    if top < 3:
        return -1, 0, 0, 0
    m = 3 + np.random.randint(0, top - 2)
    x = a + np.random.randint(0, span - m + 1)
    i1 = 1 + np.random.randint(0, m - 1)  # two distinct inner cuts in 1..m-1
    i2 = 1 + np.random.randint(0, m - 2)
    i2 += i2 >= i1
    return x, x + min(i1, i2), x + max(i1, i2), x + m


@nb.njit(cache=True, _nrt=False)
def _double_bridge4(t, pos, x, y, w, z, queue, inq, ht):
    """The double bridge (Martin, Otto and Felten): blocks B C D = t[x..y-1],
    t[y..w-1], t[w..z-1] become D C B: four edges change (fewer when blocks are
    single nodes), and no improving 2-opt, Or-opt or Or-3opt move undoes it in one
    step, where the segment swap B C -> C B is itself an Or-3opt move. In place:
    reversing the stretch gives D' C' B', reversing each block D C B."""
    _reverse(t, pos, x, z - 1)
    _reverse(t, pos, x, x + z - w - 1)
    _reverse(t, pos, x + z - w, x + z - y - 1)
    _reverse(t, pos, x + z - y, z - 1)
    _touch(ht, x, z - 1)
    m = z - x
    _push_all(queue, inq, ht, t, (x - 1, x, z - 1, z, x + z - w - 1, x + z - w, x + m - (y - x) - 1, x + m - (y - x)))


@nb.njit(cache=True, _nrt=False)
def _kick(t, pos, c, lo, hi, cand, seg_lo, seg_hi, kick_len, local, p_bridge, queue, inq, ht):
    """One perturbation: a double bridge of at most kick_len positions inside a
    priority segment (probability p_bridge), else a segment swap or a reversal.
    Returns (kicked, cost change, whether the change is known): False when the draw
    did not fit; the change of the other kicks is left to a full tour_cost."""
    p = cand[np.random.randint(0, cand.size)]
    if np.random.random() < p_bridge:
        x, y, w, z = _draw_bridge(lo[p], hi[p], kick_len, local)
        if x < 0:
            return False, 0.0, True
        n = t.shape[0]
        a, b, d, e, f, g, h, k = t[x - 1], t[x], t[y - 1], t[y], t[w - 1], t[w], t[z - 1], t[z % n]
        delta = c[a, g] + c[h, e] + c[f, b] + c[d, k] - c[a, b] - c[d, e] - c[f, g] - c[h, k]
        _double_bridge4(t, pos, x, y, w, z, queue, inq, ht)
        return True, delta, True
    x, l1, z = _draw_stretch(lo[p], hi[p], 1 << 30)
    if x < 0:
        return False, 0.0, True
    _touch(ht, 1, t.shape[0] - 1)  # a reversal may turn whole segments: undo all
    if np.random.random() < 0.5:
        _segment_swap(t, pos, x, l1, z, queue, inq, ht)
    else:
        _reverse_kick(t, pos, x, z, lo[p], hi[p], seg_lo, seg_hi, queue, inq, ht)
    return True, 0.0, False


@nb.njit(cache=True, _nrt=False)
def _push_segment_ends(t, seg_lo, seg_hi, queue, inq, ht):
    for q in range(seg_lo.shape[0]):
        _push_all(queue, inq, ht, t, (seg_lo[q], seg_hi[q], seg_lo[q] - 1, seg_hi[q] + 1))


@nb.njit(cache=True, _nrt=False)
def _repair(t, pos, c, cls, nbr, other, seg_end, queue, inq, ht, fixed_hi, seg_lo, seg_hi, dp_cost, dp_arg):
    """Local search after a kick, alternating with the exact segment orientation DP
    (scratch dp_cost, dp_arg) until neither improves. Returns the total gain."""
    n_seg = seg_lo.shape[0]
    gain = 0.0
    if n_seg > 1:  # let the other segments turn to fit the kick before repairing it
        g = _orient_segments(t, pos, c, seg_lo, seg_hi, n_seg, dp_cost, dp_arg)
        if g > 0.0:
            _touch(ht, seg_lo[0], seg_hi[n_seg - 1])
        gain += g
        _push_segment_ends(t, seg_lo, seg_hi, queue, inq, ht)
    gain += _local_search(t, pos, c, cls, nbr, other, seg_end, queue, inq, ht, 1, fixed_hi)
    for _ in range(REPAIR_ROUNDS if n_seg > 1 else 0):
        g = _orient_segments(t, pos, c, seg_lo, seg_hi, n_seg, dp_cost, dp_arg)
        if g == 0.0:
            break
        _touch(ht, seg_lo[0], seg_hi[n_seg - 1])
        _push_segment_ends(t, seg_lo, seg_hi, queue, inq, ht)
        gain += g + _local_search(t, pos, c, cls, nbr, other, seg_end, queue, inq, ht, 1, fixed_hi)
    return gain


@nb.njit(cache=True, _nrt=False)
def _restore(t, pos, src):
    _restore_range(t, pos, src, 0, t.shape[0] - 1)


@nb.njit(cache=True, _nrt=False)
def _restore_range(t, pos, src, lo, hi):
    for r in range(lo, hi + 1):
        t[r] = src[r]
        pos[t[r]] = r


@nb.njit(cache=True)
def _ils(c, cls, iters, seed, k_nbr, k_adj, fixed_hi, kick_len=1 << 30, accept_worse=0.05, worse_tol=0.02,
         restart_after=100, p_bridge=0.0, p_boundary=0.0):
    """`_ils_core` on the nodes renumbered along the nearest-neighbour tour (node 0
    stays 0, classes stay sorted): near nodes then have near numbers, so the costs a
    move reads lie in few cache lines of c (8 MB at N = 1000, beyond the caches)."""
    return _ils_renumbered(c, cls, cls, 0.0, iters, seed, k_nbr, k_adj, fixed_hi, kick_len, accept_worse, worse_tol,
                           restart_after, p_bridge, p_boundary)


@nb.njit(cache=True)
def _ils_renumbered(c, cls, near_cls, offset, iters, seed, k_nbr, k_adj, fixed_hi, kick_len, accept_worse, worse_tol,
                    restart_after, p_bridge, p_boundary):
    """`_ils`, with `_ils_core`'s near_cls and offset (see there)."""
    n = c.shape[0]
    if n < RENUMBER_MIN:
        return _ils_core(c, cls, near_cls, offset, iters, seed, k_nbr, k_adj, fixed_hi, kick_len, accept_worse,
                         worse_tol, restart_after, p_bridge, p_boundary)
    perm = _nearest_neighbour_start(c, near_cls)  # perm[0] = 0; an open route's dummy stays last
    c2 = np.empty((n, n))
    for a in range(n):
        ra = c[perm[a]]
        for b in range(n):
            c2[a, b] = ra[perm[b]]
    t2, best = _ils_core(c2, cls[perm], near_cls[perm], offset, iters, seed, k_nbr, k_adj, fixed_hi, kick_len,
                         accept_worse, worse_tol, restart_after, p_bridge, p_boundary)
    return perm[t2], best


# Bounds of the repair: rounds of the orientation DP and local search, and the
# node visits and moves of one local search (per node). Far above what a search takes
# (a few moves per kick, about n for the first tour); they end a search that the
# rounding of costs near tsp.BIG (blocked edges) lets cycle
REPAIR_ROUNDS = 20
LS_MOVES_PER_NODE = 100
PENALTY_MAX_TOUR = 1e200  # a nearest-neighbour tour dearer than this crosses blocked edges (tsp.BIG)


@nb.njit(cache=True)
def _penalised_costs(c, cls, m):
    """The costs of `_ils_penalised`: c, plus m on an edge between adjacent classes
    (k and k + 1, the last class and the start's class 0), plus 3 m between any others."""
    n = c.shape[0]
    top = cls.max()
    cp = np.empty((n, n))
    for a in range(n):
        for b in range(n):
            d = abs(cls[a] - cls[b])
            cp[a, b] = c[a, b] if d == 0 else c[a, b] + m if (d == 1 or d == top) else c[a, b] + 3.0 * m
    return cp


@nb.njit(cache=True)
def _ils_penalised(c, cls, iters, seed, k_nbr, k_adj, fixed_hi, kick_len, accept_worse, worse_tol, restart_after,
                   p_bridge, p_boundary):
    """A closed tour with job classes 1..K as a tour of one class (`_ils` with its
    Lin-Kernighan step and alpha candidates) on penalised costs (`_penalised_costs`;
    the clustered TSP's transformation, Chisman 1975), m twice the cost r of the
    class-sorted nearest-neighbour tour, the search's first tour. A class-ordered
    tour crosses K + 1 class edges, each between adjacent classes: (K + 1) m. Any
    other crosses K + 2 or more (a class in two runs), or a 3 m edge and K others: it
    costs at least (K + 2) m, more than every tour the search keeps (from the first
    on, no dearer than (K + 1) m + r plus the 2 % of r that a worse tour may add), so
    the tours stay class-ordered, and the class boundaries are edges like any other
    for every move. The tour is turned so that class 1 comes first. Three classes,
    N = 200, 80 instances x 2 seeds, mean gap to LKH-with-penalties: 0.086 % in 47 ms
    with the class-boundary moves (`_ils`), 0.025 % in 42 ms (issue 15). Falls back to `_ils` when that tour crosses
    blocked edges (m too large to add)."""
    n = c.shape[0]
    m = 2.0 * tour_cost(_nearest_neighbour_start(c, cls), c)
    if not m < PENALTY_MAX_TOUR:
        return _ils(c, cls, iters, seed, k_nbr, k_adj, fixed_hi, kick_len, accept_worse, worse_tol, restart_after,
                    p_bridge, p_boundary)
    one = np.ones(n, np.int64)
    one[0] = 0
    t, _ = _ils_renumbered(_penalised_costs(c, cls, m), one, cls, (cls.max() + 1) * m, iters, seed, k_nbr, k_adj,
                           fixed_hi, kick_len, accept_worse, worse_tol, restart_after, p_bridge, p_boundary)
    if cls[t[1]] > cls[t[n - 1]]:
        t[1:] = t[1:][::-1].copy()
    return t, tour_cost(t, c)


@nb.njit(cache=True, _nrt=False)
def _uses_alpha(t, cls, fixed_hi):
    """Whether the ILS takes alpha-nearness candidates: one class, a closed tour, from
    ALPHA_MIN_NODES nodes."""
    n = t.shape[0]
    return ALPHA_CANDIDATES > 0 and n >= ALPHA_MIN_NODES and fixed_hi == n - 1 and _one_class(t, cls, fixed_hi)


@nb.njit(cache=True)
def _ils_core(c, cls, near_cls, offset, iters, seed, k_nbr, k_adj, fixed_hi, kick_len, accept_worse, worse_tol, restart_after, p_bridge, p_boundary):
    """Iterated local search: kick (with classes, with probability p_boundary one or
    two forced class-boundary moves; else a double bridge inside a priority
    segment, or with probability 1 - p_bridge a segment swap or reversal), repair,
    accept improvements, ties and, with a small probability, slightly worse tours
    (escapes the small funnels of tiny instances); restart from the best after a
    stall of `restart_after` kicks. near_cls: the classes the neighbour lists and the
    first tour are drawn by (cls, or the real classes of `_ils_penalised`); offset:
    the part of every tour's cost that the acceptance of worse tours leaves out
    (the penalties of `_ils_penalised`, else 0; non-zero, it also keeps the alpha
    lists and the LK3 breadth at ALPHA_CANDIDATES, `_alpha_width`)."""
    np.random.seed(seed)
    n = c.shape[0]
    nbr = _neighbours(c, near_cls, k_nbr, k_adj)
    t = _nearest_neighbour_start(c, near_cls)
    seg_end = _seg_bounds(cls, t)[1]  # fixed: every move keeps the class order
    one_class = _one_class(t, cls, fixed_hi)
    other = nbr if one_class else _other_class(nbr, cls)  # read by the boundary moves only, never with one class
    pos = np.empty(n, np.int64)
    pos[t] = np.arange(n)
    queue = np.empty(n, np.int64)
    inq = np.zeros(n, np.bool_)
    ht = np.zeros(SEARCH_STATE_LEN, np.int64)  # queue head, tail; touched positions lo, hi; LK scratch
    width = _alpha_width(n, offset != 0.0)  # offset: the penalties of `_ils_penalised`
    ht[LK3_BREADTH_AT] = width
    for p in range(n):
        _push(queue, inq, ht, t[p])
    _local_search(t, pos, c, cls, nbr, other, seg_end, queue, inq, ht, 1, fixed_hi)
    cur = tour_cost(t, c)
    # record-to-record travel (Dueck 1993), with one class: with three the slack did
    # worse (N = 200, 50 instances: 0.056 -> 0.101 % above the best seen)
    slack = ACCEPT_SLACK_PER_EDGE * (cur - offset) / n if one_class else 0.0
    if _uses_alpha(t, cls, fixed_hi):  # the ascent's upper bound: the first local optimum
        nbr = alpha_candidates(c, _neighbours(c, near_cls, ALPHA_POOL, k_adj), cur, width, ASCENT_ITERATIONS)
    best_t, best = t.copy(), cur
    lo, hi, cand, seg_lo, seg_hi = _movable_segments(cls, t, fixed_hi)
    if cand.size == 0:
        return best_t, best
    dp_cost = np.empty((seg_lo.shape[0], 2))
    dp_arg = np.empty((seg_lo.shape[0], 2), np.int64)
    saved = t.copy()  # the accepted tour; t differs from it only over ht[2]..ht[3]
    stall = 0
    for _ in range(iters):
        ht[2], ht[3] = n, -1
        if seg_lo.shape[0] > 1 and np.random.random() < p_boundary:
            kicked, delta = _boundary_kick(t, pos, c, cls, nbr, hi, cand, fixed_hi, queue, inq, ht)
            if kicked and np.random.random() < P_SECOND_BOUNDARY:
                delta += _boundary_kick(t, pos, c, cls, nbr, hi, cand, fixed_hi, queue, inq, ht)[1]
            known = True
        else:
            kicked, delta, known = _kick(t, pos, c, lo, hi, cand, seg_lo, seg_hi, kick_len, one_class, p_bridge, queue,
                                          inq, ht)
        if not kicked:
            continue
        gain = _repair(t, pos, c, cls, nbr, other, hi, queue, inq, ht, fixed_hi, seg_lo, seg_hi, dp_cost, dp_arg)
        new = cur + delta - gain if known else tour_cost(t, c)  # O(1) after a double bridge
        if new <= cur + 1e-9 or new <= best + slack or np.random.random() < accept_worse and new - offset < (best - offset) * (1.0 + worse_tol):
            cur = new
            saved[ht[2] : ht[3] + 1] = t[ht[2] : ht[3] + 1]
            if new < best - 1e-9:
                best = cur = tour_cost(t, c)  # exact again: no drift of the running sums
                best_t[:] = t
                stall = 0
        else:
            _restore_range(t, pos, saved, ht[2], ht[3])
        stall += 1
        if stall > restart_after:
            _restore(t, pos, best_t)
            saved[:] = best_t
            cur, stall = best, 0
    return best_t, best
