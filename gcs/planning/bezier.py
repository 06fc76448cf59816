"""Cubic Bezier pieces, thesis (3.42)-(3.43).

(3.43) builds the cubic from two quadratics (3.42) (de Casteljau): B(s) =
(1 - s) B_{b0,b1,b2}(s) + s B_{b1,b2,b3}(s), s = t / T in [0, 1]. Its fourth
derivative is zero everywhere (thesis 3.3), so a Bezier reference gives the flatness
no torque feed-forward from snap. `to_poly` writes the same curve as ascending
polynomial coefficients in local time, zero-padded to the POLY7 layout.
"""

from __future__ import annotations

import numpy as np


def quadratic(b0, b1, b2, s):
    """(3.42)."""
    s = np.asarray(s, float)[..., None]
    return (1 - s) * ((1 - s) * b0 + s * b1) + s * ((1 - s) * b1 + s * b2)


def cubic(b, s):
    """(3.43) for control points b (4, A) at s in [0, 1]."""
    b = np.asarray(b, float)
    s_ = np.asarray(s, float)[..., None]
    return (1 - s_) * quadratic(b[0], b[1], b[2], s) + s_ * quadratic(b[1], b[2], b[3], s)


def to_poly(b, duration: float, degree: int = 7) -> np.ndarray:
    """Ascending coefficients in local time t (A, degree+1) of the cubic over [0, T]."""
    b = np.asarray(b, float)
    mono = np.array([b[0], 3 * (b[1] - b[0]), 3 * (b[0] - 2 * b[1] + b[2]), b[3] - 3 * b[2] + 3 * b[1] - b[0]])
    out = np.zeros((b.shape[1], degree + 1))
    out[:, :4] = (mono / duration ** np.arange(4)[:, None]).T
    return out
