"""A flight longer than the vehicle's trajectory memory, flown in parts.

A planned mission of 40 jobs is about 96 pieces (a HOLD for every dwell, the legs
between, the corridor pieces around obstacles); our vehicle holds TRAJ_CAPACITY
(facts.toml: 64), a stock Crazyflie 31. The data + bss budget of the Cortex-M4 image
(32 KiB, `gcs bench firmware`) leaves no room for a larger memory, so the ground cuts
the trajectory where the vehicle is at rest (velocity, acceleration and yaw rate zero
at a knot: the end of a dwell, where min-snap stops the vehicle) into parts that each
fit. The vehicle flies part k, holds its last point in HOVER (fc_commander: the end of
a trajectory hovers at its final point), the ground uploads part k + 1 while it hovers
(an upload is refused only while following) and starts it in sync. The dwell at the
cut grows by the upload and the start's lead; nothing else changes.
"""

from __future__ import annotations

import numpy as np

from gcs.errors import InputError

REST_TOLERANCE = 1e-6  # m/s, m/s^2, rad/s: a planned stop is zero to rounding (~1e-13)


def rest_knots(traj) -> list[int]:
    """Indices k in 1..K-1 of the knots (between piece k-1 and piece k) at which the
    trajectory is at rest."""
    if traj.pieces < 2:
        return []
    knots = np.cumsum(traj.durations)[:-1]
    d = traj.evaluate(knots, 2)  # (3, K-1, 4): position, velocity, acceleration
    moving = np.abs(d[1:, :, :]).max(axis=(0, 2))
    return [int(k) + 1 for k in np.nonzero(moving <= REST_TOLERANCE)[0]]


def split_at_rests(traj, capacity: int, what: str = "trajectory") -> list[tuple[int, int]]:
    """Piece ranges [a, b) covering the trajectory, each at most `capacity` pieces long,
    cut only at points of rest, as few as the greedy (longest first part) gives. One
    range when it fits. InputError names the pieces with no point of rest to cut at."""
    if capacity < 1:
        raise InputError(f"{what}: the vehicle's trajectory memory holds {capacity} pieces")
    K = traj.pieces
    rests = rest_knots(traj)
    parts, a = [], 0
    while K - a > capacity:
        cuts = [k for k in rests if a < k <= a + capacity]
        if not cuts:
            raise InputError(f"{what}: {K} pieces, the vehicle's trajectory memory holds {capacity}, and "
                             f"pieces {a}..{a + capacity - 1} have no point of rest to cut the flight at")
        parts.append((a, cuts[-1]))
        a = cuts[-1]
    parts.append((a, K))
    return parts


def part(traj, a: int, b: int):
    """Pieces [a, b) as a trajectory of their own (pieces are in local time)."""
    from gcs.trajectory import Trajectory

    return Trajectory(traj.durations[a:b], traj.coeffs[a:b])
