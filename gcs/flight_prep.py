"""Preparing a trajectory for flight on a vehicle whose commander takes off, hovers
and lands by itself: cut the parts on the floor, and approach the trajectory's start
from the hover point. Used by `gcs fly` and by the Fleet tab of the web UI."""

from __future__ import annotations

import numpy as np

from gcs.errors import InputError


def approach(traj, hover, speed: float = 0.5):
    """Prepends a rest-to-rest piece from the hover point to the trajectory's start when
    they differ (the core starts the trajectory where it is)."""
    from gcs.trajectory import Trajectory, hermite_piece

    p0 = traj.evaluate([0.0], 0)[0, 0, :3]
    d = float(np.linalg.norm(p0 - hover))
    if d < 0.02:
        return traj
    T = max(1.0, 2.0 * d / speed)
    a = np.zeros((4, 4))
    a[0, :3] = hover
    a[0, 3] = traj.evaluate([0.0], 0)[0, 0, 3]
    b = traj.evaluate([0.0], 3)[:, 0, :]
    piece = hermite_piece(a, b, T)
    c = np.zeros((traj.pieces + 1, 4, 8))
    c[0] = piece
    c[1:, :, : traj.coeffs.shape[2]] = traj.coeffs
    return Trajectory(np.r_[T, traj.durations], c)


def trim_ground(traj, home, h0: float = 0.3):
    """A planned mission starts and ends on the floor at its home; the vehicle takes off
    and lands by itself (commander), so the flown part is where the plan is at least h0
    above home. Returns (trajectory, takeoff height)."""
    t = np.linspace(0.0, traj.duration, int(traj.duration * 200) + 2)
    z = traj.evaluate(t, 0)[0, :, 2] - home[2]
    if z[0] >= 0.2:
        return traj, float(z[0])
    up = np.nonzero(z >= h0)[0]
    if up.size == 0:
        raise InputError(f"the trajectory never climbs {h0} m above its home")
    return traj.restricted(t[up[0]], t[up[-1]]), h0
