"""Compiled inner loops of gcs.planning.allocation (numba, cached): one stage (one
priority class) of the min-max (or min-total) vehicle-routing problem with per-vehicle
starts, ready times, ends and a route cap.

Routes are rows of R (m, J) with lengths L; the *extended* route k is
[starts[k], R[k, 0..L[k]-1], ends[k]]. A[i, j] is the time of edge i -> j including the
dwell at j; the end of an open route is a virtual node reached at no cost. The dwell at
each job is paid once whatever the order, so reversing a piece of route changes only
the travel part (A - dwell at the arrival).
"""

from __future__ import annotations

import numpy as np
from numba import njit

EPS = 1e-9
BLINK = 0.01  # chance that the recreate passes over a better position (diversity)


@njit(cache=True)
def _node(R, L, starts, ends, k, p):
    # one return only: numba inlines (and drops the array reference counts of) a
    # function with a single exit, not one with several (50 ns a call otherwise)
    v = R[k, p - 1] if 0 < p <= L[k] else 0
    v = starts[k] if p == 0 else v
    return ends[k] if p == L[k] + 1 else v


@njit(cache=True)
def _times(A, R, L, starts, ends, ready, k):
    """(done, final) of route k: done is nan for an empty route."""
    f = ready[k]
    prev = starts[k]
    for p in range(L[k]):
        f += A[prev, R[k, p]]
        prev = R[k, p]
    d = f
    if L[k] == 0:
        d = np.nan
    return d, f + A[prev, ends[k]]


@njit(cache=True)
def _key(done, final, ready, objective, k1, d1, f1, k2, d2, f2):
    """Objective of the stage with routes k1, k2 replaced by (d, f) (k = -1: none)."""
    dmax = 0.0
    fmax = -1e300
    travel = 0.0
    for k in range(len(done)):
        d, f = done[k], final[k]
        if k == k1:
            d, f = d1, f1
        elif k == k2:
            d, f = d2, f2
        if d == d and d > dmax:
            dmax = d
        if f > fmax:
            fmax = f
        travel += f - ready[k]
    r0, r1, r2 = dmax, fmax, travel
    if objective == 1:
        r0, r1, r2 = travel, 0.0, 0.0
    if objective == 2:
        r0, r1, r2 = fmax, travel, 0.0
    return r0, r1, r2


@njit(cache=True)
def _better(a0, a1, a2, b0, b1, b2):
    e0, e1, e2 = EPS * max(1.0, abs(b0)), EPS * max(1.0, abs(b1)), EPS * max(1.0, abs(b2))
    tie0 = abs(a0 - b0) <= e0
    tie1 = abs(a1 - b1) <= e1
    return (a0 < b0 - e0) or (tie0 and a1 < b1 - e1) or (tie0 and tie1 and a2 < b2 - e2)


@njit(cache=True)
def _all_times(A, R, L, starts, ends, ready, done, final):
    for k in range(len(L)):
        done[k], final[k] = _times(A, R, L, starts, ends, ready, k)


@njit(cache=True)
def _insert_delta(A, R, L, starts, ends, final, k, g, u):
    """(done, final) of route k after inserting u at gap g (between ext g and g + 1)."""
    a = _node(R, L, starts, ends, k, g)
    b = _node(R, L, starts, ends, k, g + 1)
    f = final[k] + A[a, u] + A[u, b] - A[a, b]
    last = _node(R, L, starts, ends, k, L[k])
    if g == L[k]:  # `if`, not a conditional expression: that one costs 60 ns a call in numba
        last = u
    return f - A[last, ends[k]], f


@njit(cache=True)
def _remove_delta(A, R, L, starts, ends, final, k, i):
    """(done, final) of route k without its job at position i."""
    a = _node(R, L, starts, ends, k, i)
    u = R[k, i]
    b = _node(R, L, starts, ends, k, i + 2)
    f = final[k] + A[a, b] - A[a, u] - A[u, b]
    last = _node(R, L, starts, ends, k, L[k])
    if i == L[k] - 1:
        last = a
    d = f - A[last, ends[k]]
    if L[k] == 1:
        d = np.nan
    return d, f


@njit(cache=True)
def _insert_at(R, L, k, g, u):
    for p in range(L[k], g, -1):
        R[k, p] = R[k, p - 1]
    R[k, g] = u
    L[k] += 1


@njit(cache=True)
def _remove_at(R, L, k, i):
    u = R[k, i]
    for p in range(i, L[k] - 1):
        R[k, p] = R[k, p + 1]
    L[k] -= 1
    return u


@njit(cache=True)
def _best_insertion(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, u, skip):
    """The best (vehicle, gap) for job u by the stage objective, within the cap."""
    bk, bg = -1, -1
    b0, b1, b2 = 1e300, 1e300, 1e300
    for k in range(len(L)):
        if k == skip or (fixed[u] >= 0 and fixed[u] != k):
            continue
        for g in range(L[k] + 1):
            d, f = _insert_delta(A, R, L, starts, ends, final, k, g, u)
            if f > cap + EPS:
                continue
            k0, k1, k2 = _key(done, final, ready, objective, k, d, f, -1, 0.0, 0.0)
            if _better(k0, k1, k2, b0, b1, b2):
                bk, bg, b0, b1, b2 = k, g, k0, k1, k2
    return bk, bg, b0, b1, b2


@njit(cache=True)
def _relocate(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, base):
    """Best move of one job out of route k to another route; True when applied."""
    b0, b1, b2 = base
    bi, bl, bg = -1, -1, -1
    for i in range(L[k]):
        u = R[k, i]
        if fixed[u] >= 0:
            continue
        dk, fk = _remove_delta(A, R, L, starts, ends, final, k, i)
        for l in range(len(L)):
            if l == k:
                continue
            for g in range(L[l] + 1):
                d, f = _insert_delta(A, R, L, starts, ends, final, l, g, u)
                if f > cap + EPS:
                    continue
                k0, k1, k2 = _key(done, final, ready, objective, k, dk, fk, l, d, f)
                if _better(k0, k1, k2, b0, b1, b2):
                    bi, bl, bg, b0, b1, b2 = i, l, g, k0, k1, k2
    if bi < 0:
        return False
    u = _remove_at(R, L, k, bi)
    _insert_at(R, L, bl, bg, u)
    return True


@njit(cache=True)
def _replace_delta(A, R, L, starts, ends, final, k, i, w):
    """(done, final) of route k with its job at position i replaced by w."""
    a = _node(R, L, starts, ends, k, i)
    u = R[k, i]
    b = _node(R, L, starts, ends, k, i + 2)
    f = final[k] + A[a, w] + A[w, b] - A[a, u] - A[u, b]
    last = _node(R, L, starts, ends, k, L[k])
    if i == L[k] - 1:
        last = w
    return f - A[last, ends[k]], f


@njit(cache=True)
def _swap(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, l, base):
    b0, b1, b2 = base
    bi, bj = -1, -1
    for i in range(L[k]):
        if fixed[R[k, i]] >= 0:
            continue
        for j in range(L[l]):
            if fixed[R[l, j]] >= 0:
                continue
            dk, fk = _replace_delta(A, R, L, starts, ends, final, k, i, R[l, j])
            dl, fl = _replace_delta(A, R, L, starts, ends, final, l, j, R[k, i])
            if fk > cap + EPS or fl > cap + EPS:
                continue
            k0, k1, k2 = _key(done, final, ready, objective, k, dk, fk, l, dl, fl)
            if _better(k0, k1, k2, b0, b1, b2):
                bi, bj, b0, b1, b2 = i, j, k0, k1, k2
    if bi < 0:
        return False
    t = R[k, bi]
    R[k, bi] = R[l, bj]
    R[l, bj] = t
    return True


@njit(cache=True)
def _prefix(A, R, L, starts, ends, ready, k, out):
    """out[p] = time after the dwell at ext node p, p = 0..L[k]."""
    out[0] = ready[k]
    prev = starts[k]
    for p in range(L[k]):
        out[p + 1] = out[p] + A[prev, R[k, p]]
        prev = R[k, p]


@njit(cache=True)
def _joined(A, R, L, starts, ends, pa, ka, i, pb, kb, j):
    """(done, final) of route ka keeping its first i jobs and taking kb's jobs after j."""
    head = _node(R, L, starts, ends, ka, i)
    end = ends[ka]
    Lb = L[kb]
    first = _node(R, L, starts, ends, kb, j + 1)
    last = _node(R, L, starts, ends, kb, Lb)
    d = pa[i] + A[head, first] + pb[Lb] - pb[min(j + 1, Lb)]
    f = d + A[last, end]
    if j >= Lb:
        d = pa[i]
        f = pa[i] + A[head, end]
        if i == 0:
            d = np.nan
    return d, f


@njit(cache=True)
def _tail_exchange(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, l, base, pk, pl):
    """2-opt*: route k keeps its first i jobs and takes l's jobs after j, l the reverse."""
    _prefix(A, R, L, starts, ends, ready, k, pk)
    _prefix(A, R, L, starts, ends, ready, l, pl)
    lo_i = 0
    for p in range(L[k]):
        if fixed[R[k, p]] == k:
            lo_i = p + 1
    lo_j = 0
    for p in range(L[l]):
        if fixed[R[l, p]] == l:
            lo_j = p + 1
    b0, b1, b2 = base
    bi, bj = -1, -1
    for i in range(lo_i, L[k] + 1):
        for j in range(lo_j, L[l] + 1):
            if i == L[k] and j == L[l]:
                continue
            dk, fk = _joined(A, R, L, starts, ends, pk, k, i, pl, l, j)
            dl, fl = _joined(A, R, L, starts, ends, pl, l, j, pk, k, i)
            if fk > cap + EPS or fl > cap + EPS:
                continue
            k0, k1, k2 = _key(done, final, ready, objective, k, dk, fk, l, dl, fl)
            if _better(k0, k1, k2, b0, b1, b2):
                bi, bj, b0, b1, b2 = i, j, k0, k1, k2
    if bi < 0:
        return False
    tk = R[k, bi:L[k]].copy()
    tl = R[l, bj:L[l]].copy()
    R[k, bi:bi + len(tl)] = tl
    R[l, bj:bj + len(tk)] = tk
    L[k], L[l] = bi + len(tl), bj + len(tk)
    return True


@njit(cache=True)
def _accepts(A, R, L, ends, ready, done, final, objective, k, f_new, last):
    """Does route k with final time f_new and last job `last` improve the stage?"""
    d_new = f_new - A[last, ends[k]]
    b0, b1, b2 = _key(done, final, ready, objective, -1, 0.0, 0.0, -1, 0.0, 0.0)
    k0, k1, k2 = _key(done, final, ready, objective, k, d_new, f_new, -1, 0.0, 0.0)
    return _better(k0, k1, k2, b0, b1, b2)


@njit(cache=True)
def _two_opt(A, D, R, L, starts, ends, ready, done, final, objective, k):
    """First improving reversal of R[k, i..j] (the travel part changes; the dwells do
    not); True when applied."""
    n = L[k]
    for i in range(1, n + 1):
        a = _node(R, L, starts, ends, k, i - 1)
        ai = _node(R, L, starts, ends, k, i)
        for j in range(i + 1, n + 1):
            aj = _node(R, L, starts, ends, k, j)
            b = _node(R, L, starts, ends, k, j + 1)
            old = (A[a, ai] - D[ai]) + (A[aj, b] - D[b])
            new = (A[a, aj] - D[aj]) + (A[ai, b] - D[b])
            if new >= old - 1e-9:
                continue
            last = ai if j == n else R[k, n - 1]
            if not _accepts(A, R, L, ends, ready, done, final, objective, k, final[k] + new - old, last):
                continue
            x, y = i - 1, j - 1
            while x < y:
                t = R[k, x]
                R[k, x] = R[k, y]
                R[k, y] = t
                x += 1
                y -= 1
            return True
    return False


@njit(cache=True)
def _move_segment(R, n, k, i, s, g):
    seg = R[k, i:i + s].copy()
    rest = np.empty(n - s, np.int64)
    q = 0
    for p in range(n):
        if p < i or p >= i + s:
            rest[q] = R[k, p]
            q += 1
    gg = g if g < i else g - s
    R[k, :gg] = rest[:gg]
    R[k, gg:gg + s] = seg
    R[k, gg + s:n] = rest[gg:]


@njit(cache=True)
def _or_opt(A, R, L, starts, ends, ready, done, final, objective, k):
    """First improving move of 1..3 consecutive jobs elsewhere in route k."""
    n = L[k]
    for s in range(1, 4):
        for i in range(0, n - s + 1):
            a = _node(R, L, starts, ends, k, i)
            first, last = R[k, i], R[k, i + s - 1]
            b = _node(R, L, starts, ends, k, i + s + 1)
            gain = A[a, first] + A[last, b] - A[a, b]
            for g in range(0, n + 1):
                if i <= g <= i + s:
                    continue
                c = _node(R, L, starts, ends, k, g)
                d = _node(R, L, starts, ends, k, g + 1)
                ins = A[c, first] + A[last, d] - A[c, d]
                if ins >= gain - 1e-9:
                    continue
                new_last = last if g == n else (a if i + s == n else R[k, n - 1])
                if not _accepts(A, R, L, ends, ready, done, final, objective, k, final[k] - gain + ins, new_last):
                    continue
                _move_segment(R, n, k, i, s, g)
                return True
    return False


@njit(cache=True)
def _intra(A, D, R, L, starts, ends, ready, done, final, objective, k):
    """2-opt and Or-opt inside route k while the stage objective improves."""
    moved = False
    for _ in range(100000):
        if (_two_opt(A, D, R, L, starts, ends, ready, done, final, objective, k)
                or _or_opt(A, R, L, starts, ends, ready, done, final, objective, k)):
            moved = True
            done[k], final[k] = _times(A, R, L, starts, ends, ready, k)
        else:
            break
    return moved


@njit(cache=True)
def _argmax_done(done, final, which):
    best, bk = -1e300, -1
    for k in range(len(done)):
        v = done[k] if which == 0 else final[k]
        if v == v and v > best:
            best, bk = v, k
    return bk


@njit(cache=True)
def _pair_moves(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, base, pk, pl):
    for l in range(len(L)):
        if l == k:
            continue
        if _tail_exchange(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, l, base, pk, pl):
            return True
        if _swap(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, l, base):
            return True
    return False


@njit(cache=True)
def local_search(A, D, R, L, starts, ends, ready, cap, fixed, objective, max_rounds):
    """Relocate, pair moves from the critical routes (all routes for the total), then
    2-opt/Or-opt in every route, until nothing improves."""
    m = len(L)
    done = np.empty(m)
    final = np.empty(m)
    pk = np.empty(R.shape[1] + 1)
    pl = np.empty(R.shape[1] + 1)
    for _ in range(max_rounds):
        _all_times(A, R, L, starts, ends, ready, done, final)
        base = _key(done, final, ready, objective, -1, 0.0, 0.0, -1, 0.0, 0.0)
        moved = False
        for s in range(m if objective == 1 else (1 if objective == 2 else 2)):
            k = s if objective == 1 else _argmax_done(done, final, 1 if objective == 2 else s)
            if k < 0 or (objective == 0 and s == 1 and k == _argmax_done(done, final, 0)):
                continue
            if _relocate(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, base):
                moved = True
                break
            if _pair_moves(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, k, base, pk, pl):
                moved = True
                break
        if moved:
            continue
        for k in range(m):
            moved |= _intra(A, D, R, L, starts, ends, ready, done, final, objective, k)
        if not moved:
            return


@njit(cache=True)
def insert_all(A, R, L, starts, ends, ready, cap, fixed, objective, jobs):
    """Cheapest insertion of jobs in the given order; -1 or the job that fits nowhere."""
    m = len(L)
    done = np.empty(m)
    final = np.empty(m)
    for u in jobs:
        _all_times(A, R, L, starts, ends, ready, done, final)
        k, g, _, _, _ = _best_insertion(A, R, L, starts, ends, ready, done, final, cap, fixed, objective, u, -1)
        if k < 0:
            return u
        _insert_at(R, L, k, g, u)
    return -1


@njit(cache=True)
def _stage_key(A, R, L, starts, ends, ready, objective):
    m = len(L)
    done = np.empty(m)
    final = np.empty(m)
    _all_times(A, R, L, starts, ends, ready, done, final)
    return _key(done, final, ready, objective, -1, 0.0, 0.0, -1, 0.0, 0.0)


@njit(cache=True)
def neighbours(A, jobs, size):
    """nb[u] = the `size` jobs of the stage nearest job u (both ways), -1 padded."""
    nb = np.full((A.shape[0], size), -1, np.int64)
    d = np.empty(len(jobs))
    for u in jobs:
        for i in range(len(jobs)):
            v = jobs[i]
            d[i] = np.inf if v == u else A[u, v] + A[v, u]
        order = np.argsort(d)
        for i in range(min(size, len(jobs) - 1)):
            nb[u, i] = jobs[order[i]]
    return nb


@njit(cache=True)
def _scalar(objective, w, dmax, fmax, travel):
    """The lexicographic key folded into one number, for the annealing's acceptance."""
    s = dmax + w * fmax + w * w * travel
    if objective == 1:
        s = travel
    if objective == 2:
        s = fmax + w * travel
    return s


@njit(cache=True)
def _soft(agg, x, inv, nsq):
    """agg joined with x: the max (nsq = 0), else a sum of (x inv)^(2^nsq) whose root
    (`_root`) is a smooth max, which also pulls down the routes just below the longest."""
    r = agg
    if x == x:
        if nsq == 0:
            r = max(agg, x)
        else:
            y = x * inv
            for _ in range(nsq):
                y *= y
            r = agg + y
    return r


@njit(cache=True)
def _root(agg, inv, nsq):
    r = agg
    if nsq > 0:
        r = agg ** (1.0 / 2 ** nsq) / inv
    return r


@njit(cache=True)
def _others(done, final, ready, k, inv, nsq):
    """(done, final) of the routes other than k joined by `_soft`, and their travel."""
    dagg, fagg, travel = 0.0, 0.0, 0.0
    for l in range(len(done)):
        if l != k:
            dagg = _soft(dagg, done[l], inv, nsq)
            fagg = _soft(fagg, final[l], inv, nsq)
            travel += final[l] - ready[l]
    return dagg, fagg, travel


@njit(cache=True)
def _locate(R, L, route_of, pos_of):
    route_of[:] = -1
    for k in range(len(L)):
        for p in range(L[k]):
            route_of[R[k, p]] = k
            pos_of[R[k, p]] = p


@njit(cache=True)
def _ruin(R, L, fixed, nb, pivot, q, lmax, route_of, pos_of, out):
    """Strings (runs of consecutive jobs) removed from the routes of the jobs nearest
    the pivot, at most one string per route, until q jobs are out; their number."""
    touched = np.zeros(len(L), np.bool_)
    nout = 0
    for c in range(-1, nb.shape[1]):
        v = pivot if c < 0 else nb[pivot, c]
        if nout >= q or v < 0:
            break
        k = route_of[v]
        if k < 0 or touched[k] or fixed[v] >= 0:
            continue
        touched[k] = True
        ls = np.random.randint(1, min(lmax, L[k], q - nout) + 1)
        first = min(max(pos_of[v] - np.random.randint(ls), 0), L[k] - ls)
        p, left = first, ls
        while left > 0 and p < L[k]:
            if fixed[R[k, p]] >= 0:
                p += 1
            else:
                u = _remove_at(R, L, k, p)
                route_of[u] = -1
                out[nout] = u
                nout += 1
            left -= 1
        for p in range(L[k]):
            pos_of[R[k, p]] = p
    return nout


@njit(cache=True)
def _gaps(R, L, nb, u, granular, route_of, pos_of, ks, gs):
    """Candidate (route, gap) pairs for job u: every gap when granular = 0, else the
    gaps either side of its `granular` nearest routed jobs and the first of every route."""
    nc = 0
    for k in range(len(L)):
        if granular == 0:
            for g in range(L[k] + 1):
                ks[nc], gs[nc] = k, g
                nc += 1
        else:
            ks[nc], gs[nc] = k, 0
            nc += 1
    for c in range(min(granular, nb.shape[1])):
        v = nb[u, c]
        if v >= 0 and route_of[v] >= 0:
            ks[nc], gs[nc] = route_of[v], pos_of[v]
            ks[nc + 1], gs[nc + 1] = route_of[v], pos_of[v] + 1
            nc += 2
    return nc


@njit(cache=True)
def _recreate(A, R, L, starts, ends, ready, done, final, cap, pen, objective, w, inv, nsq, out, nout, far, nb,
              granular, route_of, pos_of):
    """Insert the removed jobs one by one where the folded key (plus pen times the time
    over the cap; pen = 0: a hard cap) grows least, among `_gaps`, a few blinked at
    random, in a random, far-first or near-first order; False when one fits nowhere."""
    mode = np.random.randint(3)
    keys = np.random.random(nout) if mode == 0 else far[out[:nout]] * (1.0 if mode == 2 else -1.0)
    m = len(L)
    ks = np.empty(R.size + m + 2 * nb.shape[1] + 2, np.int64)
    gs = np.empty_like(ks)
    oth = np.empty((m, 3))
    for u in out[:nout][np.argsort(keys)]:
        over = _over(final, cap)
        for k in range(m):
            oth[k, 0], oth[k, 1], oth[k, 2] = _others(done, final, ready, k, inv, nsq)
        bk, bg, bs, bd, bf = -1, -1, np.inf, 0.0, 0.0
        for c in range(_gaps(R, L, nb, u, granular, route_of, pos_of, ks, gs)):
            k, g = ks[c], gs[c]
            d, f = _insert_delta(A, R, L, starts, ends, final, k, g, u)
            if f > cap + EPS and pen == 0.0:
                continue
            dd = _root(_soft(oth[k, 0], d, inv, nsq), inv, nsq) if objective == 0 else 0.0
            s = _scalar(objective, w, dd, _root(_soft(oth[k, 1], f, inv, nsq), inv, nsq), oth[k, 2] + f - ready[k])
            if pen > 0.0:
                s += pen * (over - max(0.0, final[k] - cap) + max(0.0, f - cap))
            if s < bs and np.random.random() >= BLINK:
                bk, bg, bs, bd, bf = k, g, s, d, f
        if bk < 0:
            return False
        _insert_at(R, L, bk, bg, u)
        done[bk], final[bk] = bd, bf
        route_of[u] = bk
        for p in range(bg, L[bk]):
            pos_of[R[bk, p]] = p
    return True


@njit(cache=True)
def _over(final, cap):
    """Total time of the routes over the cap."""
    s = 0.0
    for f in final:
        s += max(0.0, f - cap)
    return s


@njit(cache=True)
def _folded(A, R, L, starts, ends, ready, done, final, cap, pen, objective, w, inv, nsq):
    _all_times(A, R, L, starts, ends, ready, done, final)
    k0, k1, k2 = _key(done, final, ready, objective, -1, 0.0, 0.0, -1, 0.0, 0.0)
    dagg, fagg, travel = _others(done, final, ready, -1, inv, nsq)
    s = _scalar(objective, w, _root(dagg, inv, nsq), _root(fagg, inv, nsq), travel)
    return s + pen * _over(final, cap), k0, k1, k2


@njit(cache=True)
def ruin_recreate(A, R, L, starts, ends, ready, cap, pen, fixed, objective, nb, granular, iters, q, lmax, w, nsq, t0,
                  t1, seed):
    """Simulated annealing over ruin (strings near a random job, `_ruin`) and recreate
    (`_recreate`): a new solution is accepted when its folded key is below the current
    one plus T ln(1/U), T cooling geometrically from t0 to t1 (a record-to-record
    threshold), routes over the cap penalised by pen per second; R, L end as the best
    within the cap by the stage's lexicographic key. Returns the
    number of accepted rounds."""
    np.random.seed(seed)
    m = len(L)
    done, final = np.empty(m), np.empty(m)
    route_of, pos_of = np.full(A.shape[0], -1, np.int64), np.zeros(A.shape[0], np.int64)
    out = np.empty(R.shape[1], np.int64)
    far = np.zeros(A.shape[0])
    for k in range(m):
        for p in range(L[k]):
            far[R[k, p]] = A[starts[k], R[k, p]]
    _all_times(A, R, L, starts, ends, ready, done, final)
    inv = len(L) / max(EPS, np.sum(final - ready))  # the soft max on a scale near 1
    cur, b0, b1, b2 = _folded(A, R, L, starts, ends, ready, done, final, cap, pen, objective, w, inv, nsq)
    Rb, Lb, Rc, Lc = R.copy(), L.copy(), R.copy(), L.copy()
    movable = np.empty(R.size, np.int64)
    nm = 0
    for u in R.ravel():
        if u >= 0 and fixed[u] < 0:
            movable[nm] = u
            nm += 1
    if nm < 2:
        return 0
    movable = movable[:nm]
    accepted = 0
    for it in range(iters):
        temp = t0 * (t1 / t0) ** (it / iters)
        _locate(R, L, route_of, pos_of)
        nout = _ruin(R, L, fixed, nb, movable[np.random.randint(len(movable))], np.random.randint(1, q + 1), lmax,
                     route_of, pos_of, out)
        _all_times(A, R, L, starts, ends, ready, done, final)
        ok = _recreate(A, R, L, starts, ends, ready, done, final, cap, pen, objective, w, inv, nsq, out, nout, far,
                       nb, granular, route_of, pos_of)
        if ok:
            s, k0, k1, k2 = _folded(A, R, L, starts, ends, ready, done, final, cap, pen, objective, w, inv, nsq)
            ok = s < cur - temp * np.log(np.random.random())
        if not ok:
            R[:] = Rc
            L[:] = Lc
            continue
        accepted += 1
        cur = s
        Rc[:] = R
        Lc[:] = L
        if _better(k0, k1, k2, b0, b1, b2) and _over(final, cap) <= EPS * max(1.0, cap):
            b0, b1, b2 = k0, k1, k2
            Rb[:] = R
            Lb[:] = L
    R[:] = Rb
    L[:] = Lb
    return accepted
