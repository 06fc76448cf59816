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
        description="Start the web UI: a 3D view of a trajectory with its flatness "
        "preview (thrust, body rates, torques, rotor speeds against their limits) and a "
        "ghost vehicle on a time slider. Stop with Ctrl-C.",
        epilog="example: gcs serve --trajectory missions/figure8.csv --port 8080",
    )
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1, this machine only)")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--trajectory", metavar="FILE", help="trajectory CSV to show first")
    p.add_argument("--params", default="crazyflie2", choices=sorted(PARAM_SETS))
    p.set_defaults(func=run)


def example_trajectories() -> dict[str, Path]:
    return {f.name: f for f in sorted(REPO_MISSIONS.glob("*.csv"))} if REPO_MISSIONS.is_dir() else {}


def run(args) -> int:
    import viser

    from gcs.examples import figure_eight
    from gcs.trajectory import read_csv
    from gcs.ui.preview_app import PreviewApp

    trajectories = example_trajectories()
    first = None
    if args.trajectory:
        path = Path(args.trajectory)
        first = read_csv(path)  # bad file: exit 2 before anything starts
        trajectories = {path.name: path, **trajectories}
    server = viser.ViserServer(host=args.host, port=args.port, label="gcs", verbose=False)
    app = PreviewApp(server, args.params, trajectories)
    if first is not None:
        app.load(first, Path(args.trajectory).name)
    elif trajectories:
        name = next(iter(trajectories))
        app.load(read_csv(trajectories[name]), name)
    else:
        app.load(figure_eight(), "figure eight (built in)")
    print(f"gcs serve: open http://{args.host}:{server.get_port()} in a browser (Ctrl-C to stop)", flush=True)
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        server.stop()
    return 0
