"""The Fleet tab flies a fleet plan (issue 14): a mission with a fleet of two, planned by
the Plan tab's worker, uploaded and started from the Fleet tab on two real SITL
vehicles (wall clock, as `gcs serve` runs them) that stand at the fleet's homes
(`gcs serve`'s vehicle_homes). Each vehicle flies its own route: it passes its own
jobs and none of the other's. A vehicle that does not stand at a fleet home is refused
with a message naming where it stands and where the plan's vehicles start. No
browser: the panels on a real viser server. Parameter set: crazyflie2."""

import numpy as np
import pytest

from tests.ui.waits import until

pytestmark = pytest.mark.timeout(600)
WAIT_S = 300.0  # bounds that only decide a failure (a busy machine)
JOB_REACHED_M = 0.15


def two_vehicle_mission() -> dict:
    jobs = [("J1", [0.8, 2.0, 1.0]), ("J2", [1.2, 2.6, 1.2]), ("J3", [3.0, 2.2, 1.0]), ("J4", [3.4, 1.6, 1.1])]
    return {"version": 1, "name": "two vehicles, four jobs", "room": {"min": [0, 0, 0], "max": [4.5, 3.5, 2.0]},
            "start": [1.0, 0.5, 0.0], "return_home": True, "flight_height": 1.0,
            "jobs": [{"id": i, "position": p, "priority": 1, "dwell": 0.0} for i, p in jobs], "obstacles": [],
            "vehicle": {"params": "crazyflie2", "radius": 0.1, "max_speed": 1.0, "max_acceleration": 3.0},
            "fleet": [{"id": "cf1", "home": [1.0, 0.5, 0.0], "params": "crazyflie2"},
                      {"id": "cf2", "home": [3.0, 0.5, 0.0], "params": "crazyflie2"}]}


def _planned_app(server, doc, tmp_path, fleet, homes, clock):
    from gcs.ui.app import GcsApp
    from gcs.ui.mission_state import MissionState

    app = GcsApp(server, MissionState(doc, source="two.json"), tmp_path, fleet=fleet, homes=homes, clock=clock,
                 logs_dir=tmp_path / "logs")
    app.plan_panel.start()
    until(lambda: app.plan_panel.fleet_outcome is not None or "failed" in app.plan_panel.stage.content,
          "the fleet plan", WAIT_S, 0.1)
    assert app.plan_panel.fleet_outcome is not None and app.plan_panel.fleet_outcome.accepted
    return app


def test_the_fleet_tab_flies_each_vehicle_its_own_route(tmp_path):
    import viser

    from gcs.commands.serve import vehicle_homes
    from gcs.fleet import Fleet
    from gcs.flight_log import series
    from gcs.sitl import Simulation

    doc = two_vehicle_mission()
    sim = Simulation(2, lockstep=False, homes=vehicle_homes(doc, 2))
    fleet = Fleet(sim.ground_session())
    fleet.own_session = True
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        sim.start()
        fleet.start_heartbeats(0.25)
        app = _planned_app(server, doc, tmp_path, fleet, dict(zip(sim.ids, sim.homes)), sim.clock)
        panel, routes = app.fleet_panel, {p.id: p.jobs for p in app.plan_panel.fleet_outcome.vehicles}
        until(lambda: sorted(panel.rows) == [1, 2], "both vehicles listed", WAIT_S, 0.05)
        logs = []
        panel.on_log_closed = logs.append
        panel.act("Upload", [1, 2])
        until(lambda: all(panel.rows[v].uploaded for v in (1, 2)), "both uploaded", WAIT_S, 0.05)
        panel.act("Start", [1, 2])
        until(lambda: logs, "the flight over and its log closed", WAIT_S, 0.1)
        assert not [t for t, _ in panel.notices if "failed" in t], panel.notices
        jobs = {j["id"]: np.array(j["position"]) for j in doc["jobs"]}
        truth, _, _ = series(logs[0], {1, 2})  # every frame the flight sent, whatever the load
        for vid, fleet_id in ((1, "cf1"), (2, "cf2")):
            track = np.array(list(truth[vid].values()))
            near = {j for j, p in jobs.items() if np.min(np.linalg.norm(track - p, axis=1)) < JOB_REACHED_M}
            assert near == set(routes[fleet_id]), (vid, near, routes)
            assert fleet.vehicle(vid).mode == "idle"
    finally:
        fleet.close()
        sim.stop()
        server.stop()


def test_a_vehicle_away_from_the_fleet_homes_is_refused(tmp_path):
    import viser

    from gcs.errors import InputError

    from gcs.clocks import WallClock
    from gcs.fleet import Fleet
    from gcs.link import transport

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    fleet = Fleet(listen=[f"tcp/127.0.0.1:{transport.free_port()}"])  # no vehicle: only the route is asked
    app = None
    try:
        homes = {1: (1.0, 0.5, 0.0), 2: (2.0, 0.0, 0.0)}
        app = _planned_app(server, two_vehicle_mission(), tmp_path, fleet, homes, WallClock())
        outcome = app.plan_panel.fleet_outcome
        traj, height = app.fleet_panel._fleet_route(1, outcome)
        assert height == pytest.approx(1.0, abs=1e-6)
        assert traj is next(p for p in outcome.vehicles if p.id == "cf1").trajectory  # nothing cut: time 0 kept
        with pytest.raises(InputError, match=r"vehicle 2 stands at \(2, 0, 0\).*cf1 at \(1, 0.5, 0\), cf2 at \(3, 0.5, 0\)"):
            app.fleet_panel._fleet_route(2, outcome)
    finally:
        if app is not None:
            app.fleet_panel.close()
        fleet.close()
        server.stop()
