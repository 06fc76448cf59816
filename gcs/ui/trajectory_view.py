"""Draws a trajectory in the scene: the path as line segments coloured by speed, the
infeasible parts (by the flatness preview) in red."""

from __future__ import annotations

import numpy as np

from gcs.ui.colors import INFEASIBLE, speed_colormap


def path_segments(position: np.ndarray, velocity: np.ndarray, feasible: np.ndarray):
    """(points (N-1, 2, 3), colors (N-1, 2, 3) uint8, max speed)."""
    speed = np.linalg.norm(velocity, axis=1)
    vmax = float(speed.max()) if speed.size else 1.0
    colors = speed_colormap(speed, vmax)
    colors[~feasible] = INFEASIBLE
    points = np.stack([position[:-1], position[1:]], axis=1)
    seg_colors = np.stack([colors[:-1], colors[1:]], axis=1)
    return points, seg_colors, vmax


def draw_trajectory(scene, name: str, position, velocity, feasible, thickness: float = 0.012):
    points, colors, vmax = path_segments(position, velocity, feasible)
    return scene.add_line_segments(name, points, colors, thickness=thickness), vmax
