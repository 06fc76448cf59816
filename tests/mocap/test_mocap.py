"""gcs.mocap: cameras, the multi-camera least squares (6.29)-(6.34), (C.33)-(C.42) and
the depth cameras (6.28) with their errata, the pose from the markers, the simulated
capture (noise, occlusion, drops) and the ATT_POS_MOCAP it sends."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from gcs.mocap import solve
from gcs.mocap.bridge import _ned_cov
from gcs.mocap.cameras import Camera, look_at, rig
from gcs.mocap.markers import CRAZYFLIE_MARKERS, world_markers
from gcs.mocap.system import MocapSystem, _hidden_by_body
from gcs.model.rotation import euler_to_quat, quat_to_matrix


def _angle(a, b):
    return math.acos(min(1.0, abs(float(np.dot(a, b)) / np.linalg.norm(a) / np.linalg.norm(b))))


@pytest.fixture
def cams():
    return rig(4)


def test_projection_and_ray_round_trip(cams):
    p = np.array([0.3, -0.2, 1.1])
    for c in cams:
        uv, ok = c.project(p)
        assert ok[0]
        assert _angle(c.ray(uv)[0], p - c.position) < 1e-9


def test_behind_or_outside_the_image_is_not_seen():
    c = Camera("c", np.zeros(3), look_at([0, 0, 0], [1, 0, 0]))
    _, ok = c.project(np.array([[-1.0, 0, 0], [1.0, 5.0, 0], [1.0, 0.1, 0], [20.0, 0, 0]]))
    assert ok.tolist() == [False, False, True, False]  # behind, outside, seen, out of range


def test_thesis_erratum_rays_linear_in_angle_are_not_pinhole_rays(cams):
    """(6.25)-(6.27) equal the pinhole ray at the centre and the edge of the image,
    and not between: > 1 degree at a quarter image off-centre."""
    c = cams[0]
    for uv in ([c.width / 2, c.height / 2], [c.width, c.height / 2], [c.width / 2, 0]):
        assert _angle(c.thesis_ray([uv])[0], c.ray([uv])[0]) < 1e-6
    quarter = [[c.width * 0.75, c.height / 2]]
    assert _angle(c.thesis_ray(quarter)[0], c.ray(quarter)[0]) > math.radians(1.0)


def _J(p, c, n):  # (6.30)
    d = c - p
    return float(sum(di @ (np.eye(3) - np.outer(ni, ni)) @ di for di, ni in zip(d, n)))


def test_least_squares_point_is_the_minimiser_of_J_and_the_printed_b_is_not(cams):
    """Thesis erratum: b = sum_i P_i c_i; the printed (6.33) (no sum) misses the point."""
    rng = np.random.default_rng(4)
    p_true = np.array([0.2, 0.4, 0.9])
    c = np.array([k.position for k in cams])
    exact = p_true - c
    p, _ = solve.triangulate(c, exact)
    assert np.linalg.norm(p - p_true) < 1e-9
    assert np.linalg.norm(solve.triangulate_thesis_b(c, exact) - p_true) > 0.05
    noisy = exact + 0.02 * rng.standard_normal(exact.shape)
    noisy /= np.linalg.norm(noisy, axis=1, keepdims=True)
    p, _ = solve.triangulate(c, noisy)
    ref = minimize(_J, np.zeros(3), args=(c, noisy), method="BFGS", options={"gtol": 1e-12}).x
    assert np.linalg.norm(p - ref) < 1e-6


def test_parallel_or_single_lines_are_refused():
    c = np.array([[0.0, 0, 0], [0.1, 0, 0]])
    n = np.array([[0.0, 0, 1], [0.0, 1e-4, 1]])
    assert solve.triangulate(c, n) == (None, None)
    assert solve.triangulate(c[:1], n[:1]) == (None, None)


def test_depth_erratum_depth_is_along_the_optical_axis():
    """A disparity camera reads z-depth: c + d n / (n . n_cal) is the point; the
    printed (6.28) c + d n is too far at the image edge (14 % at 28.5 degrees)."""
    c = Camera("k", np.array([0.0, 0, 2]), look_at([0, 0, 2], [0, 0, 0]), depth=True,
               fov_x=math.radians(57), fov_y=math.radians(43))
    p = np.array([0.9, 0.0, 0.3])
    uv, ok = c.project(p)
    assert ok[0]
    n, d = c.ray(uv)[0], c.depth_of(p)[0]
    assert np.linalg.norm(solve.depth_point(c.position, n, c.n_cal, d) - p) < 1e-9
    printed = c.position + d * n
    assert np.linalg.norm(printed - p) > 0.1 * np.linalg.norm(p - c.position)
    pm, _ = solve.depth_mean([p + [0.01, 0, 0], p - [0.01, 0, 0]])
    assert np.allclose(pm, p)


def test_pose_fit_recovers_a_pose_and_needs_three_markers():
    q = euler_to_quat(np.array([0.3, -0.2, 1.4]))
    pos = np.array([0.5, -0.3, 1.2])
    w = world_markers(CRAZYFLIE_MARKERS, pos, q)
    R, p = solve.fit_pose(CRAZYFLIE_MARKERS, w)
    assert np.allclose(R, quat_to_matrix(q), atol=1e-12) and np.allclose(p, pos, atol=1e-12)
    assert solve.fit_pose(CRAZYFLIE_MARKERS[:2], w[:2]) == (None, None)
    line = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    assert solve.fit_pose(line, line + 1) == (None, None)


def test_noise_free_capture_is_exact_and_noisy_capture_is_consistent():
    q = euler_to_quat(np.array([0.1, -0.05, 0.7]))
    pos = np.array([0.3, 0.2, 1.0])
    exact = MocapSystem(pixel_sigma=0.0, occlusion_p=0.0, drop_p=0.0).frame(pos, q)
    assert np.linalg.norm(exact.pos - pos) < 1e-9 and _angle(exact.q, q) < 1e-9
    s = MocapSystem(seed=2, occlusion_p=0.0, drop_p=0.0)
    nees, err = [], []
    for i in range(200):
        p = pos + 0.3 * np.array([math.cos(i / 10), math.sin(i / 10), 0])
        sol = s.frame(p, q)
        e = sol.pos - p
        err.append(e)
        nees.append(e @ np.linalg.solve(sol.cov, e))
    assert np.sqrt(np.mean(np.sum(np.square(err), axis=1))) < 0.005
    assert 1.5 < np.mean(nees) < 5.0  # 3 for a consistent covariance


def test_drops_occlusion_and_the_body_hide_markers():
    q = np.array([1.0, 0, 0, 0])
    pos = np.array([0.0, 0, 1])
    assert MocapSystem(drop_p=0.999, seed=1).frame(pos, q) is None
    few = MocapSystem(occlusion_p=0.9, drop_p=0.0, seed=1)
    assert sum(few.frame(pos, q) is None for _ in range(50)) > 25
    cam = np.array([0.0, 0, 3])
    assert _hidden_by_body(cam, np.array([0.0, 0.005, 0.95]), pos, 0.02)      # under the board
    assert not _hidden_by_body(cam, np.array([0.0, 0.005, 1.02]), pos, 0.02)  # on top of it


def test_depth_cameras_solve_alone():
    s = MocapSystem(rig(1, depth=True), occlusion_p=0.0, drop_p=0.0, seed=3)
    pos = np.array([0.1, 0.1, 1.0])
    sol = s.frame(pos, np.array([1.0, 0, 0, 0]))
    assert sol is not None and sol.cameras == 1 and np.linalg.norm(sol.pos - pos) < 0.02


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="pixel_sigma"):
        MocapSystem(pixel_sigma=-1)
    with pytest.raises(ValueError, match="cameras"):
        rig(0)
    with pytest.raises(ValueError, match="markers"):
        MocapSystem(markers=CRAZYFLIE_MARKERS[:2])


def test_covariance_goes_out_in_ned():
    cov = np.array([[1.0, 0.1, 0.2], [0.1, 2.0, 0.3], [0.2, 0.3, 3.0]])
    out = _ned_cov(cov, 0.5)
    assert out[0] == 2.0 and out[6] == 1.0 and out[11] == 3.0  # north = ENU y, east = ENU x
    assert out[1] == 0.1 and out[2] == -0.3 and out[7] == -0.2  # down = -up
    assert out[15] == out[18] == out[20] == 0.5
