"""The page's view of a fleet plan (issue 14), on a real viser server without a browser:
routes and jobs coloured per vehicle, conflicts marked, one slider moving every ghost."""

import time
from pathlib import Path

import numpy as np
import pytest

from gcs import mission as mission_io
from gcs.mission import Separation
from gcs.planning.deconflict import with_holds
from gcs.trajectory import Trajectory
from gcs.ui.fleet_plan_view import conflict_marks, ghost_positions, vehicle_color, without_holds

REPO = Path(__file__).resolve().parents[2]


def _line(p0, p1, duration):
    """A straight line p0 -> p1 in `duration` s (one piece, degree 7)."""
    c = np.zeros((1, 4, 8))
    c[0, :3, 0] = p0
    c[0, :3, 1] = (np.asarray(p1, float) - p0) / duration
    return Trajectory([duration], c)


def test_without_holds_undoes_the_deconfliction_holds():
    rng = np.random.default_rng(3)
    traj = Trajectory(rng.uniform(0.5, 2.0, 6), rng.normal(size=(6, 4, 8)))
    for holds in ({0: 1.0}, {2: 0.5, 5: 2.0}, {0: 1.0, 3: 0.25, 6: 4.0}, {}):
        back = without_holds(with_holds(traj, holds), holds)
        np.testing.assert_array_equal(back.durations, traj.durations)
        np.testing.assert_array_equal(back.coeffs, traj.coeffs)


def test_crossing_vehicles_give_one_conflict_where_they_cross_and_layers_none():
    sep = Separation(0.3, 0.6)
    a = _line([0, 0, 1], [4, 0, 1], 4.0)  # along x
    b = _line([2, -2, 1], [2, 2, 1], 4.0)  # along y: both at (2, 0, 1) at t = 2 s
    marks = conflict_marks([a, b], ["a", "b"], sep, speed=1.5)
    assert len(marks) == 1
    m = marks[0]
    assert m.vehicles == ("a", "b") and m.kind == "conflict"
    assert abs(m.t_s - 2.0) < 0.01 and m.scaled < 0.05
    np.testing.assert_allclose(m.points.mean(axis=0), [2, 0, 1], atol=0.02)
    assert "a-b s 0.0" in m.text() and "before deconfliction" in m.text()
    high = _line([2, -2, 1.7], [2, 2, 1.7], 4.0)  # 0.7 m above: outside the 0.6 m vertical semi-axis
    assert conflict_marks([a, high], ["a", "b"], sep, speed=1.5) == []


def test_two_separate_stretches_are_two_marks_in_time_order():
    sep = Separation(0.3, 0.6)
    a = _line([0, 0, 1], [4, 0, 1], 4.0)
    # b sits at x = 1 then jumps to x = 3 (two pieces): a passes it twice
    c = np.zeros((2, 4, 8))
    c[0, :3, 0] = [1, 0.1, 1]
    c[1, :3, 0] = [3, 0.1, 1]
    b = Trajectory([2.0, 2.0], c)
    marks = conflict_marks([a, b], ["a", "b"], sep, speed=1.0)
    assert [round(m.t_s, 1) for m in marks] == [1.0, 3.0]


def test_ghosts_follow_their_own_trajectories_and_hold_their_end():
    a = _line([0, 0, 1], [4, 0, 1], 4.0)
    b = _line([0, 1, 1], [0, 3, 1], 2.0)
    np.testing.assert_allclose(ghost_positions([a, b], 1.0), [[1, 0, 1], [0, 2, 1]])
    np.testing.assert_allclose(ghost_positions([a, b], 3.0), [[3, 0, 1], [0, 3, 1]])  # b ended at t = 2


@pytest.fixture(scope="module")
def planned_app(tmp_path_factory):
    """GcsApp with missions/fleet3.json, planned through the Plan tab's worker."""
    import viser

    from gcs.ui.app import GcsApp
    from gcs.ui.mission_state import MissionState

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    m = mission_io.load(REPO / "missions" / "fleet3.json")
    app = GcsApp(server, MissionState(mission_io.to_dict(m), source="fleet3.json"), tmp_path_factory.mktemp("missions"))
    app.plan_panel.start()
    deadline = time.monotonic() + 300.0  # a busy machine: only decides a failure
    while app.plan_panel.fleet_outcome is None and time.monotonic() < deadline:
        assert "failed" not in app.plan_panel.stage.content, app.plan_panel.stage.content
        time.sleep(0.1)
    assert app.plan_panel.fleet_outcome is not None, app.plan_panel.stage.content
    yield m, app
    server.stop()


def test_fleet_plan_routes_and_jobs_are_coloured_per_vehicle(planned_app):
    m, app = planned_app
    o, view = app.plan_panel.fleet_outcome, app.plan_panel.fleet_view
    assert [v.id for v in o.vehicles] == [v.id for v in m.fleet] and o.accepted
    assert sorted(o.order) == sorted(j.id for j in m.jobs)  # every job flown once
    colors = {tuple(int(c) for c in np.asarray(view.routes[v.id].colors).reshape(-1, 3)[0]) for v in o.vehicles}
    assert len(colors) == len(m.fleet)
    for k, v in enumerate(o.vehicles):
        route = view.routes[v.id]
        assert np.all(np.asarray(route.colors).reshape(-1, 3) == vehicle_color(k))
        # the route is the vehicle's own trajectory: its first and last points
        pts = np.asarray(route.points)
        np.testing.assert_allclose(pts[0, 0], v.trajectory.evaluate([0.0], 0)[0, 0, :3], atol=1e-9)
        for j in v.jobs:
            assert app.mission.view.job_colors[j] == vehicle_color(k)
            assert app.mission.view.job_labels[j].startswith(f"{j} {v.id} #")
    assert "cf1" in app.mission.view.job_labels[o.vehicles[0].jobs[0]]


def test_conflicts_before_deconfliction_and_the_closest_approach_are_marked(planned_app):
    m, app = planned_app
    o, view = app.plan_panel.fleet_outcome, app.plan_panel.fleet_view
    before = [without_holds(v.trajectory, v.holds) for v in o.vehicles]
    # the marks agree with the planner's own check of the plans before the delays (its
    # report's "before"): conflicts exactly when it is under 1.0, the smallest the same
    # (the same grid); whether fleet3's allocation needs delays is the planner's business
    reported = o.deconfliction["before"]
    assert bool(o.conflicts) == (reported < 1.0)
    if o.conflicts:
        assert min(mk.scaled for mk in o.conflicts) == pytest.approx(reported, abs=1e-9)
    assert all(mk.scaled < 1.0 and mk.kind == "conflict" for mk in o.conflicts)
    for mk in o.conflicts:
        a, b = (o.vehicles[[v.id for v in o.vehicles].index(i)] for i in mk.vehicles)
        pa = without_holds(a.trajectory, a.holds).evaluate([mk.t_s], 0)[0, 0, :3]
        pb = without_holds(b.trajectory, b.holds).evaluate([mk.t_s], 0)[0, 0, :3]
        assert m.separation.scaled(pa - pb) < 1.0
    assert o.closest is not None and abs(o.closest.scaled - o.min_scaled_separation) < 1e-9
    assert o.closest.scaled >= 1.0 and len(view.marks) == len(o.conflicts) + 1
    assert f"{len(o.conflicts)} conflict" in view.conflicts.content and "closest" in view.conflicts.content
    assert len(before) == len(o.vehicles)


def test_the_fleet_slider_moves_every_ghost_along_its_own_trajectory(planned_app):
    _, app = planned_app
    o, view = app.plan_panel.fleet_outcome, app.plan_panel.fleet_view
    assert view.slider.max == pytest.approx(o.makespan_s, abs=0.01)
    for t in (0.0, 7.5, 20.0, o.makespan_s):
        view.slider.value = t  # as the browser sets it: the update callback moves the ghosts
        deadline = time.monotonic() + 30.0
        while not view.readout.content.startswith(f"t = {t:.2f} s") and time.monotonic() < deadline:
            time.sleep(0.02)
        for v in o.vehicles:
            want = v.trajectory.evaluate([min(t, v.trajectory.duration)], 0)[0, 0, :3]
            np.testing.assert_allclose(view.ghost_at(v.id), want, atol=1e-9)
    first, last = ghost_positions(view.trajs, 0.0), ghost_positions(view.trajs, 20.0)
    assert np.all(np.linalg.norm(last - first, axis=1) > 0.1)  # every ghost moved


def test_two_vehicles_crossing_are_marked_before_and_kept_apart_after(tmp_path):
    """Diagonals that cross at the same instant: a conflict before the deconfliction,
    none as flown (one vehicle waits)."""
    import json

    from gcs.ui.planner import plan_fleet_mission

    doc = {"version": 1, "name": "crossing", "room": {"min": [0, 0, 0], "max": [4, 4, 2.5]}, "start": [0.5, 1.0, 0.0],
           "return_home": False, "flight_height": 1.0,
           "fleet": [{"id": "a", "home": [0.5, 1.0, 0.0]}, {"id": "b", "home": [0.5, 3.0, 0.0]}],
           "jobs": [{"id": "JA", "position": [3.5, 3.0, 1.0], "vehicle": "a"},
                    {"id": "JB", "position": [3.5, 1.0, 1.0], "vehicle": "b"}], "obstacles": []}
    path = tmp_path / "crossing.json"
    path.write_text(json.dumps(doc))
    m = mission_io.load(path)
    o = plan_fleet_mission(m)
    assert o.conflicts, o.deconfliction
    for mk in o.conflicts:
        assert mk.vehicles == ("a", "b") and m.separation.scaled(mk.points[0] - mk.points[1]) < 1.0
    assert o.accepted and o.closest.scaled >= 1.0 and o.deconfliction["delays_s"]
    # as flown, the trajectories (with the wait) keep apart at every instant of the grid
    assert conflict_marks([v.trajectory for v in o.vehicles], ["a", "b"], m.separation, m.vehicle.max_speed) == []
