"""Routes around obstacles (thesis 3.2 "rudimentary obstacle avoidance", done properly).

Obstacles are axis-aligned boxes inflated by the vehicle radius plus a margin. The
shortest collision-free route between two points is searched on a 3D visibility graph
whose nodes are points on the edges of the inflated boxes (corners plus points every
`spacing` metres along each edge, nudged outwards so that a route may touch a box but
never enter it), kept when inside the room and outside every other inflated box. Two
points see each other when the segment between them does not enter the interior of
any inflated box; the room is convex, so segments between points in it stay in it.
The extra points of a route become trajectory waypoints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from gcs.errors import InputError

DEFAULT_MARGIN = 0.05
NUDGE = 1e-4  # graph nodes sit this far outside the inflated boxes


@dataclass
class Routes:
    """Shortest routes between given points. `length[i, j]` (inf if unreachable);
    `path(i, j)` the route's points from points[i] to points[j], both included."""

    points: np.ndarray
    nodes: np.ndarray
    length: np.ndarray
    _pred: np.ndarray

    def path(self, i: int, j: int) -> np.ndarray:
        if not np.isfinite(self.length[i, j]):
            raise ValueError(f"no route from point {i} to point {j}")
        allp = np.vstack([self.points, self.nodes])
        seq = [j]
        while seq[-1] != i:
            prev = self._pred[i, seq[-1]]
            if prev < 0:
                raise ValueError("broken predecessor chain")
            seq.append(int(prev))
        seq.reverse()
        return allp[seq]


def inflate(boxes_min: np.ndarray, boxes_max: np.ndarray, pad: float):
    return np.asarray(boxes_min, float) - pad, np.asarray(boxes_max, float) + pad


def segments_hit_boxes(p, q, lo, hi, tol: float = 1e-9) -> np.ndarray:
    """(S,) bool: does segment p[s]->q[s] pass through the open interior of any box?

    Slab test; a segment touching a face, an edge or a corner does not count."""
    p = np.atleast_2d(np.asarray(p, float))
    q = np.atleast_2d(np.asarray(q, float))
    hit = np.zeros(len(p), bool)
    if len(lo) == 0 or len(p) == 0:
        return hit
    d = (q - p)[:, None, :]  # (S,1,3)
    pp = p[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo[None] - pp) / d
        t2 = (hi[None] - pp) / d
    flat = np.abs(d) < 1e-15
    inside_slab = (pp > lo[None] + tol) & (pp < hi[None] - tol)
    tmin_ax = np.where(flat, np.where(inside_slab, -np.inf, np.inf), np.minimum(t1, t2))
    tmax_ax = np.where(flat, np.where(inside_slab, np.inf, -np.inf), np.maximum(t1, t2))
    tmin = np.maximum(tmin_ax.max(-1), 0.0)
    tmax = np.minimum(tmax_ax.min(-1), 1.0)
    length = np.linalg.norm(q - p, axis=1)[:, None]
    # penetration measured in metres along the segment, so grazing contacts pass
    hit = ((tmax - tmin) * np.maximum(length, 1e-12) > tol * 10).any(-1)
    return hit


def points_in_boxes(p, lo, hi, strict=True) -> np.ndarray:
    """(P, B) bool membership."""
    p = np.atleast_2d(p)[:, None, :]
    if strict:
        return ((p > lo[None]) & (p < hi[None])).all(-1)
    return ((p >= lo[None]) & (p <= hi[None])).all(-1)


def graph_nodes(lo, hi, room_min, room_max, spacing: float) -> np.ndarray:
    """Points on the 12 edges of every inflated box, nudged outwards, kept when in the
    room and outside every inflated box."""
    pts = []
    for a, b in zip(lo, hi):
        a2, b2 = a - NUDGE, b + NUDGE
        corners = np.array([[x, y, z] for x in (a2[0], b2[0]) for y in (a2[1], b2[1]) for z in (a2[2], b2[2])])
        for axis in range(3):
            others = [k for k in range(3) if k != axis]
            m = max(1, int(np.ceil((b2[axis] - a2[axis]) / spacing)))
            s = np.linspace(a2[axis], b2[axis], m + 1)
            for u in (a2[others[0]], b2[others[0]]):
                for v in (a2[others[1]], b2[others[1]]):
                    e = np.empty((m + 1, 3))
                    e[:, axis] = s
                    e[:, others[0]] = u
                    e[:, others[1]] = v
                    pts.append(e)
        pts.append(corners)
    if not pts:
        return np.zeros((0, 3))
    pts = np.unique(np.round(np.vstack(pts), 9), axis=0)
    keep = np.all((pts >= room_min) & (pts <= room_max), axis=1)
    keep &= ~points_in_boxes(pts, lo, hi).any(1)
    return pts[keep]


def shortest_routes(points, lo, hi, room_min, room_max, spacing: float = 0.25) -> Routes:
    """All-pairs shortest collision-free routes between `points` (P, 3)."""
    points = np.asarray(points, float)
    lo = np.asarray(lo, float).reshape(-1, 3)
    hi = np.asarray(hi, float).reshape(-1, 3)
    nodes = graph_nodes(lo, hi, np.asarray(room_min), np.asarray(room_max), spacing) if len(lo) else np.zeros((0, 3))
    allp = np.vstack([points, nodes])
    n_all, n_p = len(allp), len(points)
    # candidate edges: point-point, point-node and node-node (upper triangle)
    iu, ju = np.triu_indices(n_all, 1)
    blocked = segments_hit_boxes(allp[iu], allp[ju], lo, hi) if len(lo) else np.zeros(len(iu), bool)
    iu, ju = iu[~blocked], ju[~blocked]
    w = np.linalg.norm(allp[iu] - allp[ju], axis=1)
    w = np.maximum(w, 1e-12)  # csgraph treats explicit zeros as missing edges
    g = csr_matrix((np.r_[w, w], (np.r_[iu, ju], np.r_[ju, iu])), shape=(n_all, n_all))
    dist, pred = dijkstra(g, directed=False, indices=np.arange(n_p), return_predecessors=True)
    length = dist[:, :n_p]
    np.fill_diagonal(length, 0.0)
    return Routes(points, nodes, length, pred)


def check_reachable(src: str, names, points, lo, hi, room_min, room_max, length, start_index=0):
    """Raise InputError naming the first job that cannot be reached."""
    inside = points_in_boxes(points, lo, hi).any(1) if len(lo) else np.zeros(len(points), bool)
    for k, name in enumerate(names):
        if name is None:
            continue
        if not np.all((points[k] >= room_min) & (points[k] <= room_max)):
            raise InputError(f"{src}: job {name}: {points[k].tolist()} is outside the room")
        if inside[k]:
            raise InputError(
                f"{src}: job {name}: {points[k].tolist()} is within the vehicle radius plus margin of an obstacle"
            )
        if not np.isfinite(length[start_index, k]):
            raise InputError(f"{src}: job {name}: unreachable (enclosed by obstacles)")
