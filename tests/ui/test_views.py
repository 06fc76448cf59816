"""Pure helpers of the web UI (no browser)."""

import numpy as np

from gcs.model.rotation import quat_to_matrix
from gcs.ui.colors import speed_colormap
from gcs.ui.mission_panel import job_table_html
from gcs.ui.mission_view import priority_color, ray_plane_point
from gcs.ui.vehicle_view import covariance_ellipsoid


def test_click_ray_meets_job_plane():
    p = ray_plane_point([1.0, -2.0, 5.0], [0.0, 0.5, -1.0], 1.0)
    np.testing.assert_allclose(p, [1.0, 0.0, 1.0])
    assert ray_plane_point([0, 0, 5.0], [1.0, 0.0, 0.0], 1.0) is None  # parallel
    assert ray_plane_point([0, 0, 0.5], [0.0, 0.0, -1.0], 1.0) is None  # plane behind


def test_covariance_ellipsoid_reproduces_the_covariance():
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.normal(size=(3, 3))
        cov = a @ a.T * 0.01 + np.eye(3) * 1e-4
        scale, wxyz = covariance_ellipsoid(cov, sigmas=2.0)
        R = quat_to_matrix(wxyz)
        np.testing.assert_allclose(R @ np.diag((scale / 2) ** 2) @ R.T, cov, atol=1e-12)
    # the EKF's position variances (a diagonal covariance, the page's case): axis-aligned
    cov = np.diag([1e-4, 4e-4, 9e-4])
    scale, wxyz = covariance_ellipsoid(cov, sigmas=2.0)
    R = quat_to_matrix(wxyz)
    np.testing.assert_allclose(R @ np.diag((scale / 2) ** 2) @ R.T, cov, atol=1e-15)
    np.testing.assert_allclose(scale, [0.02, 0.04, 0.06])


def test_job_table_lists_jobs_with_order():
    jobs = [{"id": "J1", "position": [1, 2, 1], "priority": 2, "dwell": 1.5}, {"id": "<x>", "position": [0, 0, 1]}]
    html = job_table_html(jobs, {"J1": 2})
    assert "<td>J1</td>" in html and "<td>2</td></tr>" in html and "&lt;x&gt;" in html
    assert "No jobs yet" in job_table_html([], {})


def test_colours():
    assert priority_color(1) != priority_color(2)
    c = speed_colormap(np.array([0.0, 0.5, 1.0]), 1.0)
    assert c.dtype == np.uint8 and c[0, 2] > c[0, 0] and c[2, 0] > c[2, 2]


def test_box_edges_are_the_twelve_edges():
    from gcs.ui.mission_view import box_edges

    e = box_edges([0, 0, 0], [1, 2, 3])
    assert e.shape == (12, 2, 3)
    lengths = sorted(np.linalg.norm(e[:, 1] - e[:, 0], axis=1))
    assert lengths == [1.0] * 4 + [2.0] * 4 + [3.0] * 4
