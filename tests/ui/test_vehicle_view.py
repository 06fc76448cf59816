"""VehicleView on a real viser server (no browser): what a draw sends."""

import numpy as np
import pytest

viser = pytest.importorskip("viser")

from gcs.ui.vehicle_view import RESOLUTION, VehicleView, set_pose  # noqa: E402


@pytest.fixture
def server():
    s = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield s
    s.stop()


def _recorder(server, monkeypatch):
    sent = []
    queue = server.scene._queue_scene_message
    monkeypatch.setattr(server.scene, "_queue_scene_message", lambda m: (sent.append(m), queue(m)))
    return sent


def _fields(m):
    return {k: v for k, v in vars(m).items() if k != "name" and not k.startswith("_")}


def test_set_pose_sends_what_the_viser_setter_sends(server, monkeypatch):
    a = server.scene.add_frame("/a")
    b = server.scene.add_frame("/b")
    sent = _recorder(server, monkeypatch)
    for prop, value in (("position", (1.0, -2.5, 0.75)), ("wxyz", (0.6, 0.0, 0.8, 0.0))):
        sent.clear()
        setattr(a, prop, value)
        set_pose(b, prop, value)
        assert [type(m) for m in sent] == [type(sent[0])] * 2
        assert _fields(sent[0]) == _fields(sent[1]) and sent[1].name == "/b"
        np.testing.assert_array_equal(getattr(b, prop), value)  # the node's stored pose too


def test_set_pose_on_a_removed_node_raises_as_viser_does(server):
    a = server.scene.add_frame("/a")
    a.remove()
    with pytest.raises(RuntimeError):
        set_pose(a, "position", (1.0, 2.0, 3.0))


def test_a_draw_sends_only_what_changed_and_the_trail_as_it_grows(server, monkeypatch):
    view = VehicleView(server, "cf1", 0)
    sent = _recorder(server, monkeypatch)
    q = (1.0, 0.0, 0.0, 0.0)
    cov = np.diag([1e-4, 1e-4, 4e-4])
    for k in range(10):  # flying along x, 2 cm a draw
        view.update((0.02 * k, 0.0, 1.0), q, cov, (0.02 * k + 0.01, 0.0, 1.0), q)
    np.testing.assert_allclose(view.estimate.position, (0.18, 0.0, 1.0), atol=RESOLUTION["position"])
    np.testing.assert_allclose(view.truth.position, (0.19, 0.0, 1.0), atol=RESOLUTION["position"])
    trail = view._trail_handle
    assert trail is not None
    np.testing.assert_allclose(trail.points[-1], [[0.16, 0, 1], [0.18, 0, 1]], atol=1e-6)
    assert trail.points.shape == (9, 2, 3)  # every point of the trail, re-sent as it grew
    sent.clear()
    for _ in range(10):  # hovering within the draw's resolution: nothing to send
        view.update((0.18 + 1e-5, 0.0, 1.0), q, cov, (0.19, 0.0, 1.0), q)
    assert sent == []
    assert view._trail_handle is trail and trail.points.shape == (9, 2, 3)
    view.update((0.5, 0.0, 1.0), q, cov)  # a move is sent
    assert any(type(m).__name__ == "SetPositionMessage" and m.name == "/fleet/cf1/estimate" for m in sent)
