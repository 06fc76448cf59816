"""A binary min-heap of node numbers ordered by key[node], with each node's heap index
in pos (-1 when not in the heap), so that a lowered key moves its node up in place
(decrease-key): each node sits in the heap once. For the Dijkstra searches of
`route_kernels` and the Prim 1-trees of `alpha_nearness`; compiled into both.

The AOT build hashes this file with both kernel groups (`gcs.kernels.DEPENDS`), but
numba's JIT cache only watches the callers' files: after editing this one, touch them
(or clear their __pycache__).
"""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True, _nrt=False, inline="always")
def sift_up(heap, pos, key, i):
    """Move heap[i] up to its place (after a push at i, or after its key was lowered)."""
    v = heap[i]
    while i > 0:
        parent = (i - 1) >> 1
        u = heap[parent]
        if key[u] <= key[v]:
            break
        heap[i] = u
        pos[u] = i
        i = parent
    heap[i] = v
    pos[v] = i


@nb.njit(cache=True, _nrt=False, inline="always")
def lower(heap, pos, key, size, v):
    """After key[v] was set or lowered: push v if it is not in the heap of `size`
    entries, then move it up to its place. Returns the new size."""
    if pos[v] < 0:
        heap[size] = v
        pos[v] = size
        size += 1
    sift_up(heap, pos, key, pos[v])
    return size


@nb.njit(cache=True, _nrt=False, inline="always")
def pop(heap, pos, key, size):
    """Remove the node of smallest key from the heap of `size` entries; returns it and
    the new size."""
    top = heap[0]
    pos[top] = -1
    size -= 1
    if size > 0:
        v = heap[size]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and key[heap[c + 1]] < key[heap[c]]:
                c += 1
            if key[heap[c]] >= key[v]:
                break
            heap[i] = heap[c]
            pos[heap[i]] = i
            i = c
        heap[i] = v
        pos[v] = i
    return top, size
