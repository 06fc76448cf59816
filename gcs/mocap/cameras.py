"""Calibrated pinhole cameras of a motion-capture rig (thesis 6.3).

Camera i sits at c_i (world ENU, m) with calibration R_cal_i (camera -> world): its
optical axis n_cal_i = R_cal_i [0, 0, 1]^T as in the thesis; image x (columns u) along
the camera x axis, image y (rows v) along the camera y axis. A pixel (u, v) of an image
of N_x x N_y pixels with apertures theta_x, theta_y has the focal lengths
f_x = (N_x / 2) / tan(theta_x / 2) (likewise y) and the principal point at the centre.

Thesis erratum: (6.25)-(6.27) take the pixel offset as an angle linear in the pixel
index, alpha_x = theta_x (n_x / N_x - 1/2), and compose two rotations R_x R_y e3. A
pinhole camera's pixel index is linear in the tangent of the angle, and the ray of
pixel (u, v) is R_cal K^-1 [u, v, 1]^T normalised; the two agree at the image centre
and at its edges (both put the edge at theta / 2) only: in between, on a 60 degree
camera, they differ by 0.6 degrees at a tenth of the image from the centre and 1.1
degrees at a quarter (6 cm at 3 m), and two rotations in turn also bend the rays off
the image's diagonals. `ray` is the pinhole ray; `thesis_ray` is (6.25)-(6.27) (axes
paired and signed as the pinhole's: the thesis fixes no pixel axes), kept to show the
difference (tests/mocap/test_mocap.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# Kinect-class depth noise: sigma_z = K z^2 (m, z in m), the structured-light disparity
# quantisation (Khoshelham and Elberink 2012 report 1.4e-3 z^2 to 1.6e-3 z^2)
DEPTH_NOISE_PER_M2 = 1.5e-3


@dataclass(frozen=True)
class Camera:
    name: str
    position: np.ndarray           # c_i (m, world ENU)
    R_cal: np.ndarray              # camera -> world
    width: int = 640               # N_x
    height: int = 480              # N_y
    fov_x: float = math.radians(60.0)  # theta_x
    fov_y: float = math.radians(46.8)  # theta_y (square pixels at 640 x 480)
    depth: bool = False            # a disparity camera (6.28)
    max_range: float = 8.0         # m: markers farther are not detected
    extra: dict = field(default_factory=dict, compare=False)

    @property
    def f(self) -> tuple[float, float]:
        return (0.5 * self.width / math.tan(0.5 * self.fov_x), 0.5 * self.height / math.tan(0.5 * self.fov_y))

    @property
    def n_cal(self) -> np.ndarray:
        return self.R_cal[:, 2]

    def to_camera(self, pts) -> np.ndarray:
        return (np.asarray(pts, float) - self.position) @ self.R_cal

    def project(self, pts) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (M, 2) of world points (M, 3) and whether each is in the image, in
        front of the camera and within range."""
        pc = self.to_camera(np.atleast_2d(pts))
        z = pc[:, 2]
        fx, fy = self.f
        with np.errstate(divide="ignore", invalid="ignore"):
            uv = np.stack([0.5 * self.width + fx * pc[:, 0] / z, 0.5 * self.height + fy * pc[:, 1] / z], axis=1)
        ok = (z > 1e-3) & (np.linalg.norm(pc, axis=1) <= self.max_range)
        ok &= (uv[:, 0] >= 0) & (uv[:, 0] <= self.width) & (uv[:, 1] >= 0) & (uv[:, 1] <= self.height)
        return uv, ok

    def ray(self, uv) -> np.ndarray:
        """Unit world directions n_i of pixels (M, 2): R_cal K^-1 [u, v, 1]^T normalised."""
        uv = np.atleast_2d(np.asarray(uv, float))
        fx, fy = self.f
        d = np.stack([(uv[:, 0] - 0.5 * self.width) / fx, (uv[:, 1] - 0.5 * self.height) / fy,
                      np.ones(len(uv))], axis=1)
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        return d @ self.R_cal.T

    def thesis_ray(self, uv) -> np.ndarray:
        """(6.25)-(6.27): n = R_cal R_x R_y e3 with angles linear in the pixel index."""
        out = []
        for u, v in np.atleast_2d(np.asarray(uv, float)):
            ax = -self.fov_y * (v / self.height - 0.5)  # (6.25), about x: image rows
            ay = -self.fov_x * (u / self.width - 0.5)   # about y: image columns
            Rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
            Ry = np.array([[math.cos(ay), 0, -math.sin(ay)], [0, 1, 0], [math.sin(ay), 0, math.cos(ay)]])  # (6.26)
            out.append(self.R_cal @ Rx @ Ry @ np.array([0.0, 0.0, 1.0]))  # (6.27)
        return np.array(out)

    def depth_of(self, pts) -> np.ndarray:
        """What a disparity camera measures of world points: the depth along its optical
        axis (the z of the camera frame), not the range along the ray."""
        return self.to_camera(np.atleast_2d(pts))[:, 2]


def look_at(position, target, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """R_cal of a camera at `position` whose optical axis points at `target`, image rows
    downwards (camera y towards world -up)."""
    z = np.asarray(target, float) - np.asarray(position, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, float))
    if np.linalg.norm(x) < 1e-9:  # looking straight up or down
        x = np.cross(z, [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=1)


DEFAULT_ROOM = ((-2.0, -2.0, 0.0), (2.0, 2.0, 2.5))
MAX_CAMERAS = 32


def rig(n: int = 4, room=DEFAULT_ROOM, target_height: float = 1.0, depth: bool = False,
        **camera_kw) -> list[Camera]:
    """n cameras on the ceiling edge of the room (corners first, then around it),
    each looking at the room's centre at target_height."""
    if not 1 <= n <= MAX_CAMERAS:
        raise ValueError(f"cameras: 1..{MAX_CAMERAS}, got {n}")
    lo, hi = np.asarray(room[0], float), np.asarray(room[1], float)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, target_height])
    half = (hi[:2] - lo[:2]) / 2
    cams = []
    for i in range(n):
        a = math.pi / 4 + 2 * math.pi * i / n
        # the point of the room's rectangle in direction a (corners for n = 4)
        d = np.array([math.cos(a), math.sin(a)])
        k = min(half[0] / max(abs(d[0]), 1e-9), half[1] / max(abs(d[1]), 1e-9))
        pos = np.array([centre[0] + k * d[0], centre[1] + k * d[1], hi[2]])
        cams.append(Camera(f"cam{i + 1}", pos, look_at(pos, centre), depth=depth, **camera_kw))
    return cams
