"""Time allocation and feasibility for min-snap legs (issue 3, part 4).

Initial piece times come from a rest-to-rest trapezoidal speed profile with the
mission's max_speed and max_acceleration. Uniform time scaling by a factor s maps the
normalised min-snap solution to itself (every T_k^-7 weight scales alike), and scales
speed by 1/s and acceleration by 1/s^2, so the speed and acceleration limits are met
exactly by one scaling. Pieces that `gcs.flatness` still finds infeasible (thrust,
rotor speeds) are stretched and the leg solved again.
"""

from __future__ import annotations

import math

import numpy as np


def trapezoid_time(length: float, v_max: float, a_max: float) -> float:
    """Rest-to-rest time over `length` with |v| <= v_max, |a| <= a_max."""
    if length <= 0:
        return 0.0
    if length >= v_max**2 / a_max:
        return length / v_max + v_max / a_max
    return 2.0 * math.sqrt(length / a_max)


def limit_scale(vel: np.ndarray, acc: np.ndarray, v_max: float, a_max: float) -> float:
    """Smallest uniform time scale >= 1 after which |v| <= v_max and |a| <= a_max."""
    v = float(np.linalg.norm(vel, axis=-1).max()) if vel.size else 0.0
    a = float(np.linalg.norm(acc, axis=-1).max()) if acc.size else 0.0
    return max(1.0, v / v_max, math.sqrt(a / a_max))
