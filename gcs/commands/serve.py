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
    p.add_argument("--mission", metavar="FILE", help="mission to open (default missions/demo.json)")
    p.add_argument("--trajectory", metavar="FILE", help="trajectory CSV to preview first")
    p.add_argument("--missions-dir", metavar="DIR", default=None,
                   help="folder the page saves and loads missions in (default: missions/)")
    p.add_argument("--params", default="crazyflie2", choices=sorted(PARAM_SETS))
    p.set_defaults(func=run)


def example_trajectories() -> dict[str, Path]:
    return {f.name: f for f in sorted(REPO_MISSIONS.glob("*.csv"))} if REPO_MISSIONS.is_dir() else {}


def run(args) -> int:
    import viser

    from gcs import mission as mission_io
    from gcs.trajectory import read_csv
    from gcs.ui.app import GcsApp
    from gcs.ui.mission_state import MissionState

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
    server = viser.ViserServer(host=args.host, port=args.port, label="gcs", verbose=False)
    app = GcsApp(server, state, missions_dir, args.params, trajectories)
    if first is not None:
        app.plan_panel.preview.load(first, Path(args.trajectory).name)
    print(f"gcs serve: open http://{args.host}:{server.get_port()} in a browser (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        server.stop()
    return 0
