"""`gcs serve`: the main job, the web UI on http://127.0.0.1:8080."""

from __future__ import annotations

import time
from pathlib import Path

from gcs.errors import InputError
from gcs.model import PARAM_SETS

REPO_MISSIONS = Path(__file__).resolve().parents[2] / "missions"


def register(sub) -> None:
    p = sub.add_parser(
        "serve",
        help="serve the web UI (default http://127.0.0.1:8080)",
        description="Start the web UI: build a mission by clicking jobs and obstacles "
        "into a 3D scene, plan it (job order, route, minimum-snap trajectory), preview the "
        "thrust, body rates, torques and rotor speeds it needs against their limits, with "
        "a ghost vehicle on a time slider. Stop with Ctrl-C.",
        epilog="example: gcs serve --mission missions/demo.json --port 8080",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1, this machine only)")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--allow-origin", action="append", default=[], metavar="ORIGIN",
                   help="also accept the page's WebSocket from this origin, e.g. https://gcs.example:443 (a proxy "
                   "in front); by default only the page's own origin is (Host and Origin are checked), repeatable")
    p.add_argument("--mission", metavar="FILE", help="mission to open (default missions/demo.json)")
    p.add_argument("--trajectory", metavar="FILE", help="trajectory CSV to preview first")
    p.add_argument("--missions-dir", metavar="DIR", default=None,
                   help="folder the page saves and loads missions in (default: missions/)")
    p.add_argument("--params", default="crazyflie2", choices=sorted(PARAM_SETS))
    p.add_argument("--vehicles", type=int, default=3, help="SITL vehicles to start, 1 m apart on a line (a mission with a fleet: at its homes first; 0: none)")
    p.add_argument("--sensors", default="mocap", help="SITL sensors: perfect, uwb-toa, uwb-tdoa, mocap, flow-laser")
    p.add_argument("--logs", metavar="DIR", default="logs", help="folder for the flight logs (.tlog, one per flight)")
    p.add_argument("--crazyflie", action="append", default=[], metavar="URI",
                   help="a vehicle spoken to over CRTP (cflib URI: udp://127.0.0.1:19850 from `gcs sim`, "
                   "radio://0/80/2M/E7E7E7E7E7), through a CRTP bridge; ids after the SITL ones; repeatable")
    p.add_argument("--connect", metavar="ENDPOINT", default=None,
                   help="a Zenoh router (gcs router, tcp/ADDR:PORT): the fleet and the SITL bridges connect to it, "
                   "and vehicles bridged to it from other hosts are heard too")
    p.set_defaults(func=run)


def example_trajectories() -> dict[str, Path]:
    return {f.name: f for f in sorted(REPO_MISSIONS.glob("*.csv"))} if REPO_MISSIONS.is_dir() else {}


def run(args) -> int:
    from gcs import mission as mission_io
    from gcs.trajectory import read_csv
    from gcs.ui.app import GcsApp
    from gcs.ui import origin_guard
    from gcs.ui.mission_state import MissionState

    for origin in args.allow_origin:
        try:
            origin_guard.normalize_origin(origin)
        except ValueError as exc:
            raise InputError(f"--allow-origin: {exc}") from None

    missions_dir = Path(args.missions_dir) if args.missions_dir else REPO_MISSIONS
    mission_path = Path(args.mission) if args.mission else missions_dir / "demo.json"
    state = MissionState()
    if args.mission or mission_path.exists():
        m = mission_io.load(mission_path)  # a bad file: exit 2 before anything starts
        state = MissionState(mission_io.to_dict(m), source=mission_path.name)
    trajectories = example_trajectories()
    first = None
    if args.trajectory:
        path = Path(args.trajectory)
        first = read_csv(path)
        trajectories = {path.name: path, **trajectories}
    if not 0 <= args.vehicles <= 20:
        raise InputError(f"--vehicles: expected 0..20, got {args.vehicles}")
    import signal

    # SIGTERM (a service manager, a test fixture) stops like Ctrl-C: vehicles, bridges
    # and the Zenoh session are shut down in the finally below
    signal.signal(signal.SIGTERM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt()))
    sim = fleet = None
    crtp = []
    homes, clock = {}, None
    try:
        if args.vehicles:
            sim, fleet = _start_vehicles(args, state)
            homes, clock = dict(zip(sim.ids, sim.homes)), sim.clock
        elif args.connect:  # only vehicles on other hosts, through the router
            fleet = _routed_fleet(args.connect)
        if args.crazyflie:
            fleet, crtp, crtp_homes = _start_crazyflies(args, fleet, sim)
            homes.update(crtp_homes)
            if clock is None:
                from gcs.clocks import WallClock

                clock = WallClock()
        server = origin_guard.viser_server(args.host, args.port, args.allow_origin, label="gcs", verbose=False)
        app = GcsApp(server, state, missions_dir, args.params, trajectories, fleet=fleet,
                     homes=homes or None, clock=clock,
                     logs_dir=Path(args.logs), anchors=_anchors(args))
        if first is not None:
            app.plan_panel.preview.load(first, Path(args.trajectory).name)
        print(f"gcs serve: open http://{args.host}:{server.get_port()} in a browser (Ctrl-C to stop)", flush=True)
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        if fleet is not None:
            fleet.close()
        for b in crtp:
            b.stop()
        if sim is not None:
            sim.stop()
    return 0


def _start_crazyflies(args, fleet, sim):
    """A CRTP bridge per --crazyflie URI (vehicle ids after the SITL ones), connected to
    the fleet's endpoint (a new fleet listening on loopback when no SITL runs). Each
    vehicle's home is where its estimate says it is once found."""
    from gcs.fleet import Fleet
    from gcs.link import transport
    from gcs.link.crtp_bridge import CrtpBridgeProcess, check_uri

    uris = [check_uri(u) for u in args.crazyflie]
    if len(set(uris)) != len(uris) or len(uris) > 20:
        raise InputError("--crazyflie: at most 20 URIs, each once")
    endpoint = sim.endpoint if sim is not None else f"tcp/127.0.0.1:{transport.free_port()}"
    if getattr(args, "connect", None):  # the CRTP bridges reach the fleet through the router
        endpoint = args.connect
    own = fleet is None
    if own:
        fleet = Fleet(listen=[endpoint])
    first = (max(sim.ids) if sim is not None else 0) + 1
    bridges, homes = [], {}
    try:
        for i, uri in enumerate(uris):
            bridges.append(CrtpBridgeProcess(first + i, uri, endpoint))
            print(f"vehicle {first + i}: {uri} (CRTP), trajectory memory {bridges[-1].capacity} pieces", flush=True)
        ids = [b.vehicle_id for b in bridges]
        fleet.wait_for(ids, timeout=30.0)
        homes = {vid: _home_of(fleet.vehicle(vid)) for vid in ids}
        if own:
            fleet.start_heartbeats(0.25)
    except BaseException:
        for b in bridges:
            b.stop()
        if own:
            fleet.close()
        raise
    return fleet, bridges, homes


def _home_of(v, timeout: float = 10.0):
    """Where a vehicle stands: its estimate (ENU) on the floor (z = 0)."""
    deadline = time.monotonic() + timeout
    while v.estimate is None:
        if time.monotonic() > deadline:
            raise InputError(f"vehicle {v.vehicle_id}: no position estimate within {timeout:g} s")
        time.sleep(0.05)  # waits for telemetry to arrive; the outcome is the estimate
    x, y, _ = (float(c) for c in v.estimate["pos"])
    return (x, y, 0.0)


def _routed_fleet(endpoint: str):
    """A fleet on a client session of the router at `endpoint`, heart-beating to every
    vehicle it finds there."""
    from gcs.fleet import Fleet
    from gcs.link import transport

    fleet = Fleet(transport.open_session(connect=[transport.check_endpoint(endpoint)], routed=True))
    fleet.own_session = True
    fleet.start_heartbeats(0.25)
    return fleet


def _anchors(args):
    if not args.vehicles or not args.sensors.startswith("uwb"):
        return None
    from gcs.sitl import UWB_ANCHORS_TABLE_6_1

    return UWB_ANCHORS_TABLE_6_1


def vehicle_homes(doc: dict, n: int) -> list[tuple]:
    """Where the page's n SITL vehicles stand: a mission with a fleet puts vehicle i at
    the home of its fleet entry i (so the Fleet tab can fly the fleet plan), the others
    1 m apart on a line from the mission's start, skipping points within 0.5 m of a
    vehicle already placed."""
    import numpy as np

    start = np.asarray(doc["start"], float)
    homes = [tuple(float(v) for v in e["home"]) for e in (doc.get("fleet") or [])][:n]
    i = 0
    while len(homes) < n:  # ends: a point is skipped at most once per fleet home
        h = tuple(float(v) for v in start + [float(i), 0.0, 0.0])
        i += 1
        if all(np.linalg.norm(np.subtract(h, o)) > 0.5 for o in homes):
            homes.append(h)
    return homes


def _start_vehicles(args, state):
    """SITL vehicles (wall clock) with their bridges (one site process for all: one Zenoh
    session, one receive loop), and the fleet on a Zenoh session listening on loopback."""
    import numpy as np

    from gcs.fleet import Fleet
    from gcs.sitl import SENSORS, Simulation

    if args.sensors not in SENSORS:
        raise InputError(f"--sensors: {args.sensors!r} is not one of {', '.join(SENSORS)}")
    homes = vehicle_homes(state.doc, args.vehicles)
    sim = Simulation(args.vehicles, sensors=args.sensors, params=args.params, lockstep=False, homes=homes,
                     connect=getattr(args, "connect", None), bridge="site")
    fleet = Fleet(sim.ground_session())
    fleet.own_session = True  # closed with the fleet
    try:
        sim.start()
        fleet.start_heartbeats(0.25)
    except BaseException:
        fleet.close()
        sim.stop()
        raise
    return sim, fleet
