"""Pure parts of the page's CRLB map, camera drawing and estimator line (issue 12)."""

import numpy as np

from gcs.estimation import crlb
from gcs.mocap.cameras import Camera, look_at
from gcs.sitl import UWB_ANCHORS_TABLE_6_1
from gcs.ui.crlb_view import NO_BOUND, colorize, room_map
from gcs.ui.fleet_panel import estimator_text
from gcs.ui.mocap_view import footprint


def test_room_map_is_the_crlb_on_the_floor_plan_and_rows_run_along_y():
    xs, ys, b = room_map([-2, -1, 0], [2, 1, 2], 1.0, UWB_ANCHORS_TABLE_6_1, 0.08)
    assert b.shape == (len(ys), len(xs)) == (20, 40)
    i, j = 3, 17
    ref = crlb.rmse_bound(np.array([[xs[j], ys[i], 1.0]]), np.array(UWB_ANCHORS_TABLE_6_1), 0.08)[0]
    assert b[i, j] == ref
    img = colorize(np.array([[0.1, 0.2], [np.inf, 0.15]]), 0.1, 0.2)
    assert tuple(img[1, 0]) == (68, 1, 84) and tuple(img[1, 1]) == (253, 231, 37)  # row 0 of the data at the bottom
    assert tuple(img[0, 0]) == NO_BOUND


def test_a_camera_looking_down_sees_a_rectangle_of_floor():
    c = Camera("c", np.array([0.0, 0, 2]), look_at([0, 0, 2], [0, 0, 0]))
    fp = footprint(c)
    half_w = 2 * np.tan(c.fov_x / 2)
    assert np.allclose(np.sort(np.abs(fp[:, 0])), [half_w] * 4) and np.allclose(fp[:, 2], 0)
    up = Camera("u", np.zeros(3), look_at([0, 0, 0], [1, 0, 1]))
    assert footprint(up) is None


def test_estimator_line():
    assert estimator_text(None, {}) == "estimator: no status yet"
    t = estimator_text(1 | 16 | 32 | 1024, {"est_acc": 120.0, "est_gate": 3.0})
    assert "pos-h abs" in t and "GATED" in t and "acc 120" in t and "gate 3" in t
    assert "AIDING LOST" in estimator_text(128, {})
