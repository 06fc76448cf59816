"""Sinusoid pieces with a linear amplitude, thesis (3.44):

    x(t) = (A + B t) sin(w (t0 + t) + phi) + C,  t in [0, T].

Unlike a Bezier cubic it has non-zero snap, so the flatness gets torque feed-forward.
Derivatives in closed form (Leibniz; the amplitude is linear, so two terms):
x^(n) = (A + B t) w^n sin(theta + n pi/2) + n B w^(n-1) sin(theta + (n-1) pi/2).
`to_trajectory` fits POLY7 pieces (matching derivatives 0..3 at knots) for upload.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Sinusoid:
    A: float
    B: float
    C: float
    t0: float
    omega: float
    phi: float
    duration: float

    def evaluate(self, t, derivatives: int = 4) -> np.ndarray:
        """(derivatives+1, N) values and time derivatives at local times t."""
        t = np.atleast_1d(np.asarray(t, float))
        th = self.omega * (self.t0 + t) + self.phi
        amp = self.A + self.B * t
        out = np.empty((derivatives + 1, t.size))
        for n in range(derivatives + 1):
            out[n] = amp * self.omega**n * np.sin(th + n * np.pi / 2)
            if n >= 1:
                out[n] += n * self.B * self.omega ** (n - 1) * np.sin(th + (n - 1) * np.pi / 2)
        out[0] += self.C
        return out


def to_trajectory(axes: list, pieces: int = 8):
    """POLY7 trajectory of up to 4 sinusoids (x, y, z, yaw; None = 0) of equal duration."""
    from gcs.trajectory import from_function

    T = next(a.duration for a in axes if a is not None)
    times = np.linspace(0.0, T, pieces + 1)

    def f(t):
        out = np.zeros((4, 4))
        for k, a in enumerate(axes):
            if a is not None:
                out[:, k] = a.evaluate(np.array([t]), 3)[:, 0]
        return out

    return from_function(f, times)
