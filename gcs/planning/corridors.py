"""Convex safe regions ("corridors") around route segments, for the min-snap QP.

For a segment that avoids every inflated box, the safe region is the room intersected
with one half-space per box: a plane separating the segment from the box, found by the
separating-axis theorem (for a segment and an axis-aligned box the candidate axes are
the three box normals and the segment direction crossed with them), taking the axis
with the widest gap and putting the plane on the box's face, so the trajectory may use
all the free space up to the inflated box. The result is a convex polytope H p <= h.
"""

from __future__ import annotations

import numpy as np

_AXES = np.eye(3)


def separating_halfspace(p, q, lo, hi):
    """(normal u, offset c) with u . x <= c for the segment, u . x >= c for the box
    (touching allowed); None when the segment enters the box."""
    d = q - p
    cands = [a for a in _AXES] + [np.cross(d, a) for a in _AXES]
    best, best_gap = None, -np.inf
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    for u in cands:
        nu = np.linalg.norm(u)
        if nu < 1e-12:
            continue
        u = u / nu
        sp_, sq_ = float(u @ p), float(u @ q)
        bv = corners @ u
        s_lo, s_hi = min(sp_, sq_), max(sp_, sq_)
        b_lo, b_hi = float(bv.min()), float(bv.max())
        for sign, gap, c in ((1.0, b_lo - s_hi, b_lo), (-1.0, s_lo - b_hi, -b_hi)):
            if gap > best_gap:
                best_gap, best = gap, (sign * u, c)
    if best_gap < -1e-9:
        return None
    return best


WALL_MARGIN = 0.02  # m: the corridor keeps this far from the room's walls where it can


def segment_corridor(p, q, lo, hi, room_min, room_max, wall_margin: float = WALL_MARGIN):
    """H (m, 3), h (m,) of the safe polytope around segment p-q.

    The room is shrunk by `wall_margin` (but never past the segment itself, e.g. a
    start on the floor) because the QP checks the corridor at samples only."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    rmin = np.minimum(np.asarray(room_min, float) + wall_margin, np.minimum(p, q))
    rmax = np.maximum(np.asarray(room_max, float) - wall_margin, np.maximum(p, q))
    H = [np.eye(3), -np.eye(3)]
    h = [rmax, -rmin]
    for a, b in zip(lo, hi):
        s = separating_halfspace(np.asarray(p, float), np.asarray(q, float), a, b)
        if s is None:
            raise ValueError("segment passes through an inflated obstacle")
        H.append(s[0][None, :])
        h.append(np.array([s[1]]))
    return np.vstack(H), np.concatenate(h)
