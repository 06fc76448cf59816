"""Cramer-Rao lower bound of UWB positioning, (6.42)-(6.43) and (C.1)-(C.7).

TOA (C.6)-(C.7): with N anchors at p_i and i.i.d. range noise N(0, sigma^2), the Fisher
information of the position is J = sum_i u_i u_i^T / sigma^2 with u_i = (p - p_i) /
|p - p_i|; the bound on the RMS position error of any unbiased estimator is
sqrt(trace(J^-1)).

TDOA (6.40): the N arrival times share the tag's unknown clock offset, so what is
measured is N - 1 differences d_i - d_1 (anchor 1 the reference), with noise w_i - w_1:
covariance sigma^2 (I + 1 1^T). Then J = G^T (sigma^2 (I + 1 1^T))^-1 G with rows
G_i = (u_i - u_1)^T. Any other choice of N - 1 independent pairs gives the same J (the
information in the differences does not depend on how they are formed); the SITL's
consecutive pairs (i, i + 1) are that too. Thesis erratum: the thesis derives the bound
for TOA only and applies "the same" to TDOA in words; the form above is the bound for
its measurement equation (6.40) with Theta_i = Theta_j. tests/estimation/test_crlb.py checks it
against the Fisher information of the N TOA ranges with one unknown common offset.

Where J is singular (on a plane of coplanar anchors, fewer than 3 or 4 anchors) the
bound is infinite (reported as None in JSON)."""

from __future__ import annotations

import numpy as np

from gcs.errors import InputError

MAX_ANCHORS = 64
MAX_GRID_CELLS = 250_000
MODES = ("toa", "tdoa")


def anchors_array(anchors) -> np.ndarray:
    """(N, 3) float array of anchor positions, checked."""
    a = np.asarray(anchors, dtype=float)
    if a.ndim != 2 or a.shape[1] != 3 or not 1 <= a.shape[0] <= MAX_ANCHORS:
        raise InputError(f"anchors: want 1..{MAX_ANCHORS} positions [x, y, z], got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError("anchors: positions must be finite")
    return a


def fisher(points: np.ndarray, anchors: np.ndarray, sigma: float, mode: str = "toa") -> np.ndarray:
    """Fisher information J (..., 3, 3) at points (..., 3)."""
    d = points[..., None, :] - anchors  # (..., N, 3)
    r = np.linalg.norm(d, axis=-1, keepdims=True)
    u = d / np.where(r > 1e-9, r, np.nan)
    if mode == "toa":
        return np.einsum("...ni,...nj->...ij", u, u) / sigma**2
    if mode != "tdoa":
        raise InputError(f"--mode: {mode!r} is not one of {', '.join(MODES)}")
    n = anchors.shape[0]
    if n < 2:
        return np.zeros(points.shape[:-1] + (3, 3))
    g = u[..., 1:, :] - u[..., :1, :]  # (..., N-1, 3)
    # (I + 1 1^T)^-1 = I - 1 1^T / N (Sherman-Morrison with N - 1 ones)
    m = n - 1
    cinv = (np.eye(m) - np.ones((m, m)) / n) / sigma**2
    return np.einsum("...ki,kl,...lj->...ij", g, cinv, g)


def rmse_bound(points: np.ndarray, anchors, sigma: float, mode: str = "toa") -> np.ndarray:
    """sqrt(trace(J^-1)) at points (..., 3); inf where J is singular."""
    a = anchors_array(anchors)
    if not (np.isfinite(sigma) and sigma > 0):
        raise InputError(f"--sigma: must be a positive number of metres, got {sigma}")
    J = fisher(np.asarray(points, dtype=float), a, float(sigma), mode)
    flat = J.reshape(-1, 3, 3)
    out = np.full(flat.shape[0], np.inf)
    ok = np.all(np.isfinite(flat), axis=(1, 2))
    cond = np.full(flat.shape[0], np.inf)
    cond[ok] = np.linalg.cond(flat[ok])
    good = ok & (cond < 1e12)
    if np.any(good):
        out[good] = np.sqrt(np.trace(np.linalg.inv(flat[good]), axis1=1, axis2=2))
    return out.reshape(J.shape[:-2])


def grid_axes(anchors: np.ndarray, step: float, margin: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """x and y axes covering the anchors' footprint plus `margin`, spaced `step`."""
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"--grid: must be a positive spacing in metres, got {step}")
    lo = anchors[:, :2].min(axis=0) - margin
    hi = anchors[:, :2].max(axis=0) + margin
    n = np.floor((hi - lo) / step + 1e-9).astype(int) + 1
    if n[0] * n[1] > MAX_GRID_CELLS:
        raise InputError(f"--grid: {step} m gives {n[0]} x {n[1]} cells, more than {MAX_GRID_CELLS}")
    return lo[0] + step * np.arange(n[0]), lo[1] + step * np.arange(n[1])


def crlb_map(anchors, height: float, sigma: float, step: float, mode: str = "toa") -> dict:
    """{"x", "y", "z", "mode", "sigma_m", "anchors", "rmse_bound_m"}: row i is y[i],
    column j is x[j]; None where the bound is infinite."""
    if mode not in MODES:
        raise InputError(f"--mode: {mode!r} is not one of {', '.join(MODES)}")
    if not (np.isfinite(height) and abs(height) <= 1e3):
        raise InputError(f"--height: must be a finite height in metres (|H| <= 1000), got {height}")
    a = anchors_array(anchors)
    xs, ys = grid_axes(a, step)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X, Y, np.full_like(X, height)], axis=-1)
    b = rmse_bound(pts, a, sigma, mode)
    rows = [[float(v) if np.isfinite(v) else None for v in row] for row in b]
    return {"x": [float(v) for v in xs], "y": [float(v) for v in ys], "z": float(height), "mode": mode,
            "sigma_m": float(sigma), "anchors": a.tolist(), "rmse_bound_m": rows}


def bound_along(points, anchors, sigma: float, mode: str = "toa") -> float:
    """RMS over a path of the pointwise bound (what an estimator flying it could reach
    at best): sqrt(mean(trace J^-1))."""
    b = rmse_bound(np.asarray(points, dtype=float), anchors, sigma, mode)
    return float(np.sqrt(np.mean(b**2)))
