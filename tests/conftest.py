import numpy as np
import pytest

from gcs.trajectory import from_function


def lissajous_with_yaw(t: float) -> np.ndarray:
    """Derivatives 0..4 of a smooth 3D curve with yaw motion (x, y, z, yaw)."""
    out = np.zeros((5, 4))
    for k in range(5):
        ph = k * np.pi / 2
        out[k, 0] = 0.8 * 1.2**k * np.cos(1.2 * t + ph)
        out[k, 1] = 0.5 * 2.0**k * np.sin(2.0 * t + ph)
        out[k, 2] = 0.2 * 1.5**k * np.sin(1.5 * t + ph)
        out[k, 3] = 0.7 * 0.9**k * np.sin(0.9 * t + ph)
    out[0, 2] += 1.0
    return out


@pytest.fixture
def yaw_trajectory():
    """Degree-7 pieces (C3 at the knots) along a Lissajous curve, with yaw motion."""
    return from_function(lissajous_with_yaw, np.linspace(0.0, 3.0, 7))
