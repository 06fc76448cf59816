"""Draws one vehicle of the fleet in the scene: its estimated pose (solid marker)
beside its true pose (SITL only, a translucent marker), a trail of recent estimated
positions, and its position covariance as a 2-sigma ellipsoid."""

from __future__ import annotations

from collections import deque

import numpy as np

from viser import _messages

from gcs.model.rotation import matrix_to_quat
from gcs.ui.vehicle_marker import add_vehicle_marker

TRAIL_POINTS = 400
POSE_MESSAGES = {"position": getattr(_messages, "SetPositionMessage", None),  # looked up once
                 "wxyz": getattr(_messages, "SetOrientationMessage", None)}
RESOLUTION = {"position": 5e-4, "wxyz": 1e-4, "scale": 5e-4}  # what a draw can show (m, -, m)
VEHICLE_COLORS = [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (86, 180, 233), (230, 159, 0)]


def covariance_ellipsoid(cov: np.ndarray, sigmas: float = 2.0):
    """(scale (3,), wxyz) of the ellipsoid x^T cov^-1 x = sigmas^2 as a scaled and
    rotated unit sphere. Eigenvectors form a right-handed rotation."""
    cov = 0.5 * (np.asarray(cov, float) + np.asarray(cov, float).T)
    if not np.any(cov - np.diag(np.diag(cov))):  # axis-aligned (the EKF's position variances)
        return sigmas * np.sqrt(np.clip(np.diag(cov), 1e-12, None)), np.array([1.0, 0.0, 0.0, 0.0])
    w, v = np.linalg.eigh(cov)
    if np.linalg.det(v) < 0:
        v[:, 0] = -v[:, 0]
    scale = sigmas * np.sqrt(np.clip(w, 1e-12, None))
    return scale, matrix_to_quat(v)


def set_pose(handle, prop: str, value: tuple) -> None:
    """handle.position or handle.wxyz = value, as viser's setter does it (the node's
    stored pose, then a SetPositionMessage/SetOrientationMessage through the scene's
    queue), without its cast and np.allclose (~60 us a set; a page of 20 vehicles sets
    ~5000 a second). viser 1.x internals: when they are not there, the public setter."""
    impl = getattr(handle, "_impl", None)
    make = POSE_MESSAGES[prop]
    queue = getattr(getattr(impl, "api", None), "_queue_scene_message", None)
    if make is None or queue is None or getattr(impl, "removed", True):
        setattr(handle, prop, value)  # viser's own path (and its error on a removed node)
        return
    getattr(impl, prop)[:] = value
    queue(make(impl.name, value))


class VehicleView:
    def __init__(self, server, vehicle_id: str, index: int, params="crazyflie2"):
        self.server = server
        self.name = f"/fleet/{vehicle_id}"
        color = VEHICLE_COLORS[index % len(VEHICLE_COLORS)]
        self.estimate = add_vehicle_marker(server.scene, f"{self.name}/estimate", params, color=color)
        self.truth = add_vehicle_marker(server.scene, f"{self.name}/truth", params, color=(160, 160, 160), opacity=0.35)
        self.truth.visible = False
        self.label = server.scene.add_label(f"{self.name}/estimate/label", vehicle_id, position=(0, 0, 0.12))
        self.ellipsoid = server.scene.add_icosphere(f"{self.name}/covariance", radius=1.0, color=color, opacity=0.25, subdivisions=2)
        self.ellipsoid.visible = False
        self.color = color
        self.trail = deque(maxlen=TRAIL_POINTS)
        self._trail_handle = None
        self._updates = 0
        self._sent: dict[tuple[str, str], object] = {}  # (node, property) -> the value last set
        self._trail_sent = 0  # trail points appended when the trail was last sent
        self._trail_appended = 0

    def update(self, estimate_pos, estimate_q, cov=None, truth_pos=None, truth_q=None) -> None:
        """Move the markers (called at the telemetry rate), all in one message batch
        (`server.atomic()`): the page never draws the estimate moved and its ellipsoid
        or truth not yet."""
        with self.server.atomic():
            self._update(estimate_pos, estimate_q, cov, truth_pos, truth_q)

    def _set(self, node: str, prop: str, value) -> None:
        """handle `node`'s property set to value rounded to what a draw shows
        (RESOLUTION), unless that is the value last set (a viser setter costs ~50 us even
        when it then finds nothing changed)."""
        if prop in RESOLUTION:
            r = RESOLUTION[prop]
            value = tuple(round(float(x) / r) * r for x in value)
        if self._sent.get((node, prop)) == value:
            return
        if prop in ("position", "wxyz"):
            set_pose(getattr(self, node), prop, value)
        else:
            setattr(getattr(self, node), prop, value)
        self._sent[(node, prop)] = value

    def _update(self, estimate_pos, estimate_q, cov, truth_pos, truth_q) -> None:
        p = np.asarray(estimate_pos, float)
        self._set("estimate", "position", tuple(p.tolist()))
        self._set("estimate", "wxyz", tuple(np.asarray(estimate_q, float).tolist()))
        if truth_pos is not None:
            self._set("truth", "visible", True)
            self._set("truth", "position", tuple(np.asarray(truth_pos, float).tolist()))
            if truth_q is not None:
                self._set("truth", "wxyz", tuple(np.asarray(truth_q, float).tolist()))
        if cov is not None and np.all(np.isfinite(cov)):
            scale, wxyz = covariance_ellipsoid(cov)
            self._set("ellipsoid", "visible", True)
            self._set("ellipsoid", "position", tuple(p.tolist()))
            self._set("ellipsoid", "wxyz", tuple(np.asarray(wxyz, float).tolist()))
            self._set("ellipsoid", "scale", tuple(np.asarray(scale, float).tolist()))
        if not self.trail or np.linalg.norm(p - self.trail[-1]) > 0.01:
            self.trail.append(p)
            self._trail_appended += 1
        self._updates += 1
        if self._updates % 5 == 0 and len(self.trail) > 1 and self._trail_appended != self._trail_sent:
            # the trail at a fifth of the rate, when it has grown
            self._trail_sent = self._trail_appended
            pts = np.array(self.trail, np.float32)
            segments = np.stack([pts[:-1], pts[1:]], 1)
            if self._trail_handle is None:
                self._trail_handle = self.server.scene.add_line_segments(
                    f"{self.name}/trail", segments, colors=self.color, thickness=0.006)
            else:  # a props update (~0.07 ms), not a new node (~0.6 ms)
                self._trail_handle.points = segments

    def clear_trail(self) -> None:
        self.trail.clear()
        self._trail_sent = self._trail_appended = 0
        if self._trail_handle is not None:
            self._trail_handle.remove()
            self._trail_handle = None

    def remove(self) -> None:
        self.server.scene.remove_by_name(self.name)
