"""`gcs fly MISSION_OR_TRAJ`: a SITL flight of a plan, start to landing.

The command line of gcs.flight (which starts the vehicles, flies and measures; see its
docstring for the figures printed).
"""

from __future__ import annotations

import math

import numpy as np

DESCRIPTION = __doc__.split("\n\n")[0].split(": ", 1)[1]


def _clean(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    if isinstance(o, np.generic):
        return _clean(o.item())
    return o


def run(args) -> int:
    from gcs.cli import print_json
    from gcs.logs.tlog import new_log_path

    # every flight is recorded: --log FILE, or a new file in the logs folder
    log = args.log or str(new_log_path(args.logs))
    from gcs.flight import fly

    r = fly(args.file, vehicles=args.vehicles, sensors=args.sensors, lockstep=args.lockstep,
            loss=args.loss, log=log, key_file=args.key_file, params=args.params, seed=args.seed,
            crazyflies=args.crazyflie, connect=args.connect, bridge=args.bridge,
            **{k: v for k, v in (("rotor_model", args.rotor_model), ("controller", args.controller))
               if v is not None})
    r = _clean(r)
    if args.json:
        print_json(r)
    elif r.get("kind") == "crtp":
        _print_crtp(r, log)
    else:
        for vid, v in r["vehicles"].items():
            print(f"vehicle {vid}: tracking RMSE {v['tracking_rmse_m']:.4f} m, estimate RMSE "
                  f"{v['estimate_rmse_m']:.4f} m, upload {v['upload_ms']:.1f} ms, landed "
                  f"{v['home_error_m']:.3f} m from home")
        if len(r["vehicles"]) > 1:
            print(f"start skew {r['start_skew_ms']:.3f} ms ({r['start_skew_clock']})")
        print(f"real-time factor {r['realtime_factor']:.1f}; flight log {log}")
    return 0


def _print_crtp(r: dict, log: str) -> None:
    def f(x, spec):
        return "?" if x is None else format(x, spec)

    for vid, v in r["vehicles"].items():
        print(f"vehicle {vid} ({v['uri']}): tracking RMSE (estimate to setpoint) {f(v['tracking_rmse_m'], '.4f')} m, "
              f"upload {v['upload_ms']:.0f} ms ({v['upload_pieces']} of {v['capacity']} pieces), "
              f"landed {f(v['home_error_m'], '.3f')} m from home")
    late = f", {r['start_late_ms']:.3f} ms after the time asked for" if "start_late_ms" in r else ""
    print(f"start: {r['start']}, skew {r['start_skew_ms']:.3f} ms ({r['start_skew_clock']}){late}; flight log {log}")


def register(sub) -> None:
    p = sub.add_parser("fly", help="fly a mission or trajectory in SITL, start to landing",
                       description=DESCRIPTION + ". Vehicles on a line 1 m apart, each flying the "
                       "trajectory shifted by its offset; RMSEs from the flight log.",
                       epilog="example: gcs fly traj.csv --vehicles 3 --sensors uwb-toa --lockstep "
                       "--log flight.tlog --json")
    p.add_argument("file", help="mission (.json, planned with gcs.planning) or trajectory CSV")
    p.add_argument("--vehicles", type=int, default=1, help="number of vehicles (default 1)")
    p.add_argument("--sensors", default="perfect",
                   help="perfect | uwb-toa | uwb-tdoa | mocap | flow-laser (default perfect)")
    p.add_argument("--lockstep", action="store_true",
                   help="lock-step simulation, as fast as the CPU allows (default: wall clock)")
    p.add_argument("--loss", type=float, default=0.0, help="link fault injection: frame loss P")
    p.add_argument("--log", help="write the flight log (.tlog) here (never overwritten)")
    p.add_argument("--logs", default="logs", metavar="DIR",
                   help="without --log: a new log per flight in this folder (default logs/)")
    p.add_argument("--key-file", help="fleet key (gcs keys new): sign the link")
    p.add_argument("--params", default="crazyflie2", help="vehicle parameter set")
    p.add_argument("--seed", type=int, default=1, help="seed of the sensor noise and clocks")
    p.add_argument("--rotor-model", choices=("dc", "lag"), default=None,
                   help="SITL rotors: the DC motor of 2.3 (default) or a 15 ms lag")
    p.add_argument("--controller", choices=("se3", "pid", "lqr", "lqri"), default=None,  # gcs.sitl.CONTROLLERS
                   help="the core's controller: se3 | pid | lqr | lqri (default: the parameter "
                   "set's, se3; lqr/lqri fly the firmware's default gains, gcs.model.lqr)")
    p.add_argument("--crazyflie", action="append", default=[], metavar="URI",
                   help="fly this vehicle over CRTP instead of a SITL one (cflib URI: udp://127.0.0.1:19850 from "
                   "`gcs sim`, radio://0/80/2M/E7E7E7E7E7); repeatable: several start by one broadcast")
    p.add_argument("--connect", metavar="ENDPOINT", default=None,
                   help="a Zenoh router (gcs router, tcp/ADDR:PORT): the ground and the vehicles' bridges "
                   "connect to it instead of the ground listening on loopback")
    p.add_argument("--bridge", choices=("vehicle", "site"), default="vehicle",
                   help="the SITL vehicles' bridges: a process each (default), or one process for all "
                   "(site: one Zenoh session, one receive loop)")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.set_defaults(func=run)
