"""Built-in example trajectories: what `gcs serve` shows before a mission is planned,
and what benchmarks run on."""

from __future__ import annotations

import numpy as np

from gcs.trajectory import Trajectory, from_function


def _figure_eight_derivatives(t: float, period: float = 8.0, height: float = 1.0) -> np.ndarray:
    """Derivatives 0..4 of a figure eight (1.0 m x 0.5 m) at `height`, yaw facing
    slowly left and right, ramped smoothly in and out so it starts and ends at rest."""
    out = np.zeros((5, 4))
    # smooth time warp s(t): s' = 0 at both ends (a 7th-order smoothstep of t/period)
    u = np.clip(t / period, 0.0, 1.0)
    basis = np.array([35, -84, 70, -20], dtype=float)  # 35u^4 - 84u^5 + 70u^6 - 20u^7
    powers = np.array([4, 5, 6, 7])
    s_derivs = np.zeros(5)
    for k in range(5):
        coef = basis * np.array([np.prod(np.arange(p - k + 1, p + 1)) if k else 1 for p in powers])
        ex = powers - k
        s_derivs[k] = np.sum(np.where(ex >= 0, coef * u ** np.maximum(ex, 0), 0.0)) / period**k
    phase = 2 * np.pi * s_derivs[0]
    # chain rule (Faa di Bruno) for f(phase(t)) up to 4th order
    p1, p2, p3, p4 = (2 * np.pi * s_derivs[k] for k in range(1, 5))
    for axis, (amp, freq, const) in enumerate([(1.0, 1.0, 0.0), (0.5, 2.0, 0.0), (0.0, 0.0, height), (0.5, 1.0, 0.0)]):
        f = [amp * freq**k * np.sin(freq * phase + k * np.pi / 2) for k in range(5)]
        out[0, axis] = f[0] + const
        out[1, axis] = f[1] * p1
        out[2, axis] = f[2] * p1**2 + f[1] * p2
        out[3, axis] = f[3] * p1**3 + 3 * f[2] * p1 * p2 + f[1] * p3
        out[4, axis] = f[4] * p1**4 + 6 * f[3] * p1**2 * p2 + f[2] * (3 * p2**2 + 4 * p1 * p3) + f[1] * p4
    return out


def figure_eight(period: float = 8.0, pieces: int = 16, height: float = 1.0) -> Trajectory:
    """A figure eight as degree-7 pieces, continuous up to jerk."""
    return from_function(lambda t: _figure_eight_derivatives(t, period, height), np.linspace(0.0, period, pieces + 1))
