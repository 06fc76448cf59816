"""A SITL flight of a plan, start to landing: the library behind `gcs fly`.

Starts N SITL vehicles (on a line 1 m apart along x, vehicle i at home + (i - 1, 0, 0))
and their bridges, finds them on Zenoh, checks and uploads to each the trajectory
shifted by its home, arms them, takes off to the trajectory's start height, starts
them together (TIMESYNC offsets, "start at T"), waits for the end, lands, and computes
from the flight log:

  tracking_rmse_m   RMSE of the true position (ODOMETRY, component 25) against the
                    setpoint (POSITION_TARGET_LOCAL_NED) while following the trajectory
  estimate_rmse_m   RMSE of the estimate (ODOMETRY, component 1) against the truth
                    over the same window
  log_sha256        digest of the flight log: in lock-step the log holds simulated time
                    only and two runs with the same seed give the same bytes
  realtime_factor   simulated seconds per wall second of the flight (lock-step)
  upload_ms         wall time of the upload
  start_skew_ms     (several vehicles) spread of the instants they started at: in
                    lock-step on the shared simulated clock, in wall-clock mode on the
                    machine's CLOCK_MONOTONIC (each SITL prints the monotonic instant of
                    its boot, and reports the start time it accepted in a STATUSTEXT)

Lock-step is a co-simulation (gcs.clocks.LockstepClock): every wait of the ground runs
on simulated time, so the flight is the same at any load.
"""

from __future__ import annotations

import os
import time

import numpy as np

from gcs.errors import InputError
from gcs.flight_log import analyse_tlog, log_digest, open_log, release  # noqa: F401 (analyse_tlog: the library's face)
from gcs.flight_prep import (HEARTBEAT_PERIOD_S, FlightPlan, arm_and_take_off, check_capacity,  # noqa: F401
                             load_trajectory, plan_flight, wait_until)

MAX_VEHICLES = 50


def _check_args(sensors: str, vehicles: int, loss: float) -> None:
    from gcs.sitl import SENSORS

    if sensors not in SENSORS:
        raise InputError(f"--sensors: {sensors!r} is not one of {', '.join(SENSORS)}")
    if vehicles < 1 or vehicles > MAX_VEHICLES:
        raise InputError(f"--vehicles: 1..{MAX_VEHICLES}")
    if not 0.0 <= loss < 1.0:
        raise InputError("--loss: must be in [0, 1)")


def _lockstep_heartbeats(fleet, ids):
    """The before_step hook of the lock-step clock: a ground heartbeat every
    HEARTBEAT_PERIOD_S of simulated time."""
    last = [-10**12]
    period_us = int(HEARTBEAT_PERIOD_S * 1e6)

    def beat(t_us: int) -> None:
        if t_us - last[0] >= period_us:
            fleet.heartbeat(ids)
            last[0] = t_us

    return beat


def fly(path_or_traj, *, vehicles: int = 1, sensors: str = "perfect", lockstep: bool = True,
        loss: float = 0.0, log: str | None = None, key_file: str | None = None,
        params: str = "crazyflie2", seed: int = 1, cut_link_at_s: float | None = None,
        cut_vehicle: int = 1, rotor_tau: float | None = None, overrides: dict | None = None,
        rotor_model: str = "dc", controller: str = "se3", crazyflies=None,
        connect: str | None = None, bridge: str = "vehicle") -> dict:
    """Flies `path_or_traj` (a file name or a Trajectory) in SITL; returns the figures of
    the module docstring per vehicle and for vehicle 1 at the top level. `bridge`: a
    bridge process per vehicle, or "site": one for all (gcs.sitl.Simulation). `crazyflies`
    (cflib URIs): fly those vehicles over CRTP instead (gcs.crtp_flight). `connect`: a
    Zenoh router (gcs router) the ground and the bridges connect to, instead of the
    ground listening on loopback."""
    from gcs.fleet import Fleet
    from gcs.link import signing
    from gcs.sitl import Simulation

    if crazyflies:
        from gcs.crtp_flight import fly_crazyflies

        return fly_crazyflies(str(path_or_traj) if isinstance(path_or_traj, os.PathLike) else path_or_traj,
                              list(crazyflies), log=log, seed=seed)
    _check_args(sensors, vehicles, loss)
    from gcs.flight_fleet import fleet_flight_plan, fleet_report

    fleet_flight = fleet_flight_plan(path_or_traj, seed)  # a mission with a fleet: one vehicle per entry
    if fleet_flight is not None:
        plan, volume, fleet_planned = fleet_flight
        vehicles = len(plan.homes)
    elif isinstance(path_or_traj, (str, os.PathLike)):
        traj, home0, volume = load_trajectory(str(path_or_traj), seed)
        what = str(path_or_traj)
    else:
        traj, home0, volume, what = path_or_traj, None, None, "trajectory"
    if fleet_flight is None and volume is not None and vehicles > 1:  # copies 1 m apart along x: the room, widened
        volume = (volume[0], (volume[1][0] + vehicles - 1.0, *volume[1][1:]))
    if fleet_flight is None:
        plan = plan_flight(traj, home0, vehicles, what, volume)
    key = signing.read_key(key_file) if key_file else None
    tlog, tmp = open_log(log)
    ids = list(range(1, vehicles + 1))
    sim = Simulation(vehicles, sensors=sensors, params=params, lockstep=lockstep, loss=loss,
                     key_file=key_file, homes=[tuple(h) for h in plan.homes], seed=seed,
                     rotor_tau=rotor_tau, overrides=overrides, rotor_model=rotor_model, controller=controller,
                     volume=volume, connect=connect, bridge=bridge)
    fleet = session = None
    wall0 = time.perf_counter()
    try:
        session = sim.ground_session()
        fleet = Fleet(session, key=key, tlog=tlog, seed=seed)
        sim.start()
        clock = sim.attach(fleet, _lockstep_heartbeats(fleet, ids) if lockstep else None)
        if not lockstep:
            fleet.start_heartbeats(HEARTBEAT_PERIOD_S, ids)
        flown = _fly_plan(sim, fleet, clock, plan, ids, cut_link_at_s, cut_vehicle)
        flown["wall_s"] = time.perf_counter() - wall0
        flown["sim_s"] = clock.now_us() / 1e6 if lockstep else flown["wall_s"]
        fleet.close()
        fleet = None
        tlog.close()
        result = {"params": params, "sensors": sensors, "rotor_model": rotor_model, "controller": controller,
                  "lockstep": lockstep, "loss": loss, "seed": seed,
                  "log": None if tmp else str(tlog.path)}
        result.update(_report(sim, plan, ids, flown, tlog.path, lockstep))
        if fleet_flight is not None:
            result.update(fleet_report(fleet_planned))
        return result
    finally:
        release(fleet, tlog, tmp, sim.stop, session.close if session is not None else None)


def _fly_plan(sim, fleet, clock, plan: FlightPlan, ids, cut_link_at_s, cut_vehicle) -> dict:
    """Upload, arm, take off, start in sync, follow (optionally cutting one vehicle's
    link), land; a flight in parts (gcs.flight_parts) uploads and starts each next part
    while the vehicles hover at the rest its last one ended at. Returns what the report
    needs."""
    vs = {vid: fleet.vehicle(vid) for vid in ids}
    if cut_link_at_s is not None and len(plan.parts) > 1:
        raise InputError(f"a link cut is flown in one upload; this flight has {len(plan.parts)} (gcs.flight_parts)")
    for vid, v in vs.items():  # asked once, for the longest upload, before any is sent
        check_capacity(v, max((plan.part_pieces(k, vid) for k in range(len(plan.parts))), key=len), f"vehicle {vid}")
    uploads = [_upload_part(sim, vs, plan, 0)]
    arm_and_take_off(vs, {vid: plan.height for vid in ids}, clock)
    clock.wait(0.5)
    syncs, windows = [], {vid: [] for vid in ids}
    landing = ids
    out = {"uploads": uploads, "syncs": syncs, "windows": windows, "duration": plan.trajectory.duration}
    for k in range(len(plan.parts)):
        if k > 0:
            wait_until(clock, lambda: all(vs[v].mode == "hover" for v in ids), 5.0)
            uploads.append(_upload_part(sim, vs, plan, k))
        syncs.append(fleet.sync_start(ids, clock, lead_s=0.5, upload_ids={v: uploads[k][v].upload_id for v in ids}))
        duration = plan.part_duration(k)
        for vid in ids:
            windows[vid].append((syncs[k]["starts"][vid], syncs[k]["starts"][vid] + int(duration * 1e6)))
        to_start_s = max(0.0, (syncs[k]["t_ground_us"] - clock.now_us()) / 1e6)
        if cut_link_at_s is not None:
            clock.wait(to_start_s + cut_link_at_s)
            out.update(_cut_link(sim, fleet, clock, ids.index(cut_vehicle)))
            clock.wait(max(0.0, duration - cut_link_at_s) + 12.0)  # the vehicle is on its own
            landing = [v for v in ids if v != cut_vehicle]
        else:
            clock.wait(to_start_s + duration + 0.3)
    for vid in landing:
        vs[vid].land()
    wait_until(clock, lambda: all(vs[v].mode == "idle" and vs[v].custom.get("landed") for v in landing), 20.0)
    clock.wait(0.2)
    clock.barrier()
    out["sync"] = syncs[0]
    out["stats"] = fleet.stats()
    out["finals"] = {vid: (vs[vid].truth or {}).get("pos") for vid in vs}
    out["modes"] = {vid: vs[vid].mode for vid in vs}
    return out


def _upload_part(sim, vs: dict, plan: FlightPlan, k: int) -> dict:
    """Upload k of the plan to every vehicle."""
    retry = 0.02 if sim.loss == 0 else 0.03
    return {vid: v.upload(plan.part_pieces(k, vid), retry_timeout=retry) for vid, v in vs.items()}


def _cut_link(sim, fleet, clock, idx: int) -> dict:
    """Cuts one vehicle's link as a radio out of range would: in lock-step through the
    simulated link (its bridge drops everything but the clock), in wall-clock mode by
    killing its bridge. Returns when (and whether) the fleet noticed."""
    vid = sim.ids[idx]
    if clock.lockstep:
        clock.set_cut(vid)
        clock.barrier()
    else:
        sim.bridges[idx].kill()
    out = {"link_cut_at_us": clock.now_us()}
    t_cut = time.monotonic()
    out["fleet_reported_loss"] = bool(fleet.wait_lost(vid, timeout=10.0))
    out["fleet_loss_report_s"] = time.monotonic() - t_cut
    out["cut_vehicle"] = vid
    return out


def _report(sim, plan: FlightPlan, ids, flown: dict, log_path, lockstep: bool) -> dict:
    uploads, sync = flown["uploads"], flown["sync"]
    starts = sync["starts"]
    duration = flown["duration"]
    analysis = analyse_tlog(log_path, flown["windows"])
    if lockstep:  # start instants on a common clock
        inst = [starts[v] - sim.sitls[i].clock_offset_us for i, v in enumerate(ids)]
    else:
        inst = [sim.sitls[i].vehicle_to_monotonic_us(starts[v]) for i, v in enumerate(ids)]
    r = {"vehicles": {}, "log_sha256": log_digest(log_path),
         "start_skew_ms": (max(inst) - min(inst)) / 1e3,
         "start_skew_clock": "simulated" if lockstep else "CLOCK_MONOTONIC",
         "realtime_factor": flown["sim_s"] / flown["wall_s"] if lockstep else 1.0,
         "sim_s": flown["sim_s"], "wall_s": flown["wall_s"], "trajectory_s": duration,
         "uploads": len(uploads)}
    for i, vid in enumerate(ids):
        r["vehicles"][str(vid)] = _vehicle_report(sim.sitls[i], plan.homes[i], analysis[vid],
                                                  [u[vid] for u in uploads], sync, vid, flown, lockstep)
    for k in ("link_cut_at_us", "fleet_reported_loss", "fleet_loss_report_s"):
        if k in flown:
            r[k] = flown[k]
    if "cut_vehicle" in flown:
        r["cut_vehicle_console"] = sim.sitls[ids.index(flown["cut_vehicle"])].modes()
    first = r["vehicles"]["1"]  # the contract's top-level figures for a single vehicle
    for k in ("tracking_rmse_m", "estimate_rmse_m", "upload_ms"):
        r[k] = first[k]
    return r


def _vehicle_report(sitl, home, a: dict, uploads: list, sync, vid: int, flown: dict, lockstep: bool) -> dict:
    fin = a["final_position"] if a["final_position"] is not None else flown["finals"][vid]
    return {
        "home": [float(h) for h in home],
        "tracking_rmse_m": a["tracking_rmse_m"],
        "estimate_rmse_m": a["estimate_rmse_m"],
        "samples": a["samples"],
        "upload_ms": sum(u.elapsed_s for u in uploads) * 1e3,
        "upload_pieces": sum(u.pieces for u in uploads),
        "upload_frames_sent": sum(u.frames_sent for u in uploads),
        "clock_offset_us": sync["offsets_us"][vid],
        "true_clock_offset_us": sitl.clock_offset_us if lockstep else None,
        "start_us": sync["starts"][vid],
        "final_position": None if fin is None else [float(x) for x in fin],
        "home_error_m": None if fin is None else float(np.linalg.norm(np.asarray(fin) - home)),
        "final_mode": flown["modes"][vid],
        "modes": [m["mode"] for m in sitl.modes()],
        "failsafe_events": sum(1 for m in sitl.modes() if m["link_lost"] > 0),
        "link": flown["stats"][vid],
    }


