"""`gcs fly ... --crazyflie URI`: the flight of gcs.flight for vehicles spoken to over
CRTP (a Crazyflie by radio, or `gcs sim`'s udp:// face), through one CRTP bridge
process per URI (gcs.link.crtp_bridge) on the fleet's Zenoh keys.

What differs from a SITL flight (gcs.flight):
  - the vehicles are where they are: each one's home is its estimate when found, and
    vehicle i flies the trajectory shifted by (home_i - home_1) in x and y;
  - the ground asks each vehicle for its trajectory capacity (PARAM TRAJ_CAPACITY,
    which the bridge reads from the CRTP memory info: 64 on our firmware, 31 on a stock
    Crazyflie's 4 KiB memory) and refuses a longer trajectory before any upload,
    naming the vehicle, the pieces and the capacity;
  - the start: several vehicles (all on udp://) are started by one broadcast, as
    Crazyswarm2 does: each bridge first defines its committed trajectory under a shared
    id and sets the vehicle's group mask (the bridge's group arm), then one high-level
    START for the group goes to every vehicle back to back (crtp_bridge.broadcast_start);
    one vehicle, or a radio:// link, gets the fleet's clock-synchronised START;
  - the skew: each vehicle logs the instant it started (fc.trajStartUs), which the
    bridge reports (STATUSTEXT started_us=); mapped to the ground clock by each
    vehicle's TIMESYNC offset, the spread of those instants is start_skew_ms;
  - no truth: tracking_rmse_m is the estimate (ODOMETRY, component 1) against the
    setpoint (POSITION_TARGET_LOCAL_NED) while following, from the flight log (the
    MAVLink frames the bridge maps the log blocks to).
"""

from __future__ import annotations

import math
import time

import numpy as np

from gcs.errors import InputError
from gcs.link.upload import query_capacity  # the ground asks every vehicle alike

GROUP_MASK = 1  # every vehicle of one flight in group 1
START_LEAD_S = 0.5


def _wait_estimates(vs: dict, timeout: float = 15.0) -> dict:
    deadline = time.monotonic() + timeout
    while any(v.estimate is None for v in vs.values()):
        if time.monotonic() > deadline:
            missing = [vid for vid, v in vs.items() if v.estimate is None]
            raise RuntimeError(f"vehicles {missing}: no position estimate within {timeout:g} s")
        time.sleep(0.05)  # telemetry arriving; the outcome is the estimate
    return {vid: np.array([*v.estimate["pos"][:2], 0.0]) for vid, v in vs.items()}


def prepare(traj, homes: dict, capacities: dict, uris: dict, what: str, volume=None):
    """Each vehicle's pieces (shifted by its home against vehicle 1's, an approach from
    its hover point), checked against its capacity and its acceptance rules before any
    is sent. Returns (pieces by id, takeoff height, the shifted trajectories)."""
    from gcs.flight_prep import approach, check_flyable, trim_ground
    from gcs.link.upload import pieces_from_trajectory

    first = min(homes)
    flown, height = trim_ground(traj, homes[first])
    pieces, trajs = {}, {}
    for vid, home in homes.items():
        t = approach(flown.shifted(home - homes[first]), home + [0.0, 0.0, height])
        trajs[vid] = t
        pieces[vid] = pieces_from_trajectory(t)
        cap = capacities[vid]
        if cap is not None and len(pieces[vid]) > cap:
            raise InputError(f"{what}: vehicle {vid} ({uris[vid]}): the trajectory has {len(pieces[vid])} pieces, "
                             f"the vehicle's trajectory memory holds {cap} (split the mission or shorten it)")
        check_flyable(pieces[vid], f"{what}: vehicle {vid} ({uris[vid]})", volume)
    return pieces, height, trajs


def start_all(fleet, vs: dict, uris: dict, uploads: dict, clock) -> dict:
    """Starts every vehicle: by one broadcast when there are several and all are on
    udp://, else by the fleet's synchronised START. Returns the method, the ground
    instants each vehicle reported it started at and their spread."""
    from gcs.link import crtp_bridge, dialect

    d = dialect.load()
    offsets = {vid: v.timesync(clock, samples=10)[0] for vid, v in vs.items()}
    seen = {vid: len(v.statustext) for vid, v in vs.items()}
    out = {"offsets_us": offsets}
    broadcast = len(vs) > 1 and all(u.startswith("udp://") for u in uris.values())
    if broadcast:
        for vid, v in vs.items():
            r = v.command(d.MAV_CMD_GCS_TRAJECTORY_START, (0, 0, 1, uploads[vid].upload_id, GROUP_MASK), timeout=2.0,
                          retries=3)
            if r != d.MAV_RESULT_ACCEPTED:
                raise RuntimeError(f"vehicle {vid}: group start refused (MAV_RESULT {r})")
        sent = crtp_bridge.broadcast_start([uris[v] for v in sorted(vs)], GROUP_MASK)
        out.update(method="broadcast", broadcast_spread_us=sent["spread_us"])
    else:
        sync = fleet.sync_start(sorted(vs), clock, lead_s=START_LEAD_S,
                                upload_ids={v: uploads[v].upload_id for v in vs})
        out.update(method="sync START", asked_us=sync["starts"])
    started = {vid: _started_us(v, seen[vid]) for vid, v in vs.items()}
    out["started_us"] = started  # vehicle clocks
    ground = {vid: started[vid] - offsets[vid] for vid in vs}
    out["started_ground_us"] = ground
    out["start_skew_ms"] = (max(ground.values()) - min(ground.values())) / 1e3
    if "asked_us" in out:  # how late each started against the time asked for (its own clock)
        out["start_late_ms"] = max(started[v] - out["asked_us"][v] for v in vs) / 1e3
    return out


def _started_us(v, after: int, timeout: float = 10.0) -> int:
    deadline = time.monotonic() + timeout
    while True:
        for _, text in v.statustext[after:]:
            if text.startswith("started_us="):
                return int(text.split()[0].split("=")[1])
        if time.monotonic() > deadline:
            raise RuntimeError(f"vehicle {v.vehicle_id}: did not report a start (fc.trajStartUs) "
                               f"within {timeout:g} s (mode {v.mode})")
        time.sleep(0.02)  # the report comes with a log block; the outcome is the report


def fly_crazyflies(path_or_traj, uris, *, log=None, seed: int = 1, what: str | None = None) -> dict:
    """Flies the plan on the CRTP vehicles `uris` (ids 1..n); the figures of the module
    docstring per vehicle and the start skew."""
    from gcs.clocks import WallClock
    from gcs.fleet import Fleet
    from gcs.flight_log import open_log
    from gcs.flight_prep import HEARTBEAT_PERIOD_S, load_trajectory
    from gcs.flight_prep import arm_and_take_off
    from gcs.link import transport
    from gcs.link.crtp_bridge import CrtpBridgeProcess, check_uri

    uris = [check_uri(u) for u in uris]
    if not uris or len(set(uris)) != len(uris) or len(uris) > 20:
        raise InputError("--crazyflie: 1..20 URIs, each once")
    if isinstance(path_or_traj, str):
        traj, _, volume = load_trajectory(path_or_traj, seed)
        what = what or path_or_traj
    else:
        traj, volume, what = path_or_traj, None, what or "trajectory"
    tlog, tmp = open_log(log)
    endpoint = f"tcp/127.0.0.1:{transport.free_port()}"
    fleet, bridges = None, []
    wall0 = time.perf_counter()
    try:
        fleet = Fleet(listen=[endpoint], tlog=tlog, seed=None)
        for i, uri in enumerate(uris):
            bridges.append(CrtpBridgeProcess(i + 1, uri, endpoint))
        ids = [b.vehicle_id for b in bridges]
        by_id = dict(zip(ids, uris))
        fleet.wait_for(ids, timeout=30.0)
        clock = WallClock()
        fleet.attach_clock(clock)
        fleet.start_heartbeats(HEARTBEAT_PERIOD_S, ids)
        vs = {vid: fleet.vehicle(vid) for vid in ids}
        homes = _wait_estimates(vs)
        caps = {vid: query_capacity(vs[vid]) for vid in ids}
        pieces, height, trajs = prepare(traj, homes, caps, by_id, what, volume)
        uploads = {vid: vs[vid].upload(pieces[vid], retry_timeout=0.2) for vid in ids}
        arm_and_take_off(vs, {vid: height for vid in ids}, clock)
        clock.wait(0.5)
        start = start_all(fleet, vs, by_id, uploads, clock)
        _follow_and_land(clock, vs, start, trajs)
        finals = {vid: None if v.estimate is None else np.asarray(v.estimate["pos"], float) for vid, v in vs.items()}
        modes = {vid: v.mode for vid, v in vs.items()}
        stats = fleet.stats()
        fleet.close()
        fleet = None
        tlog.close()
        track = tracking_from_log(tlog.path, {vid: (start["started_us"][vid], start["started_us"][vid]
                                                     + int(trajs[vid].duration * 1e6)) for vid in ids})
        r = {"kind": "crtp", "log": None if tmp else str(tlog.path), "start": start["method"],
             "start_skew_ms": start["start_skew_ms"], "start_skew_clock": "ground clock via TIMESYNC offsets",
             "wall_s": time.perf_counter() - wall0, "trajectory_s": max(t.duration for t in trajs.values()),
             "vehicles": {}}
        for k in ("broadcast_spread_us", "start_late_ms"):
            if k in start:
                r[k] = start[k]
        for b in bridges:
            vid = b.vehicle_id
            r["vehicles"][str(vid)] = _vehicle_report(b, caps[vid], homes[vid], uploads[vid], track[vid], start,
                                                      finals[vid], modes[vid], stats.get(vid))
        r["tracking_rmse_m"] = r["vehicles"]["1"]["tracking_rmse_m"]
        return r
    finally:
        from gcs.flight_log import release

        release(fleet, tlog, tmp, *(b.stop for b in bridges))


def _follow_and_land(clock, vs: dict, start: dict, trajs: dict) -> None:
    """Waits out every vehicle's trajectory from its start, lands those still up and
    waits until all are landed."""
    from gcs.flight_prep import wait_until

    end_us = max(start["started_ground_us"][v] + int(trajs[v].duration * 1e6) for v in vs)
    clock.wait(max(0.0, (end_us - clock.now_us()) / 1e6) + 0.3)
    wait_until(clock, lambda: all(v.mode != "follow" for v in vs.values()), 5.0)
    for v in vs.values():
        if v.mode in ("hover", "follow"):
            v.land()
    wait_until(clock, lambda: all(v.mode == "idle" and v.custom.get("landed") for v in vs.values()), 20.0)
    clock.wait(0.3)


def _vehicle_report(b, capacity, home, upload, track: dict, start: dict, fin, mode, link) -> dict:
    vid = b.vehicle_id
    return {"uri": b.uri, "capacity": capacity, "connect_ms": b.connect_ms,
            "home": home.tolist(), "upload_ms": upload.elapsed_s * 1e3,
            "upload_pieces": upload.pieces, "tracking_rmse_m": track["rmse"],
            "samples": track["samples"], "started_us": start["started_us"][vid],
            "clock_offset_us": start["offsets_us"][vid],
            "final_position": None if fin is None else fin.tolist(),
            "home_error_m": None if fin is None else float(np.linalg.norm(fin[:2] - home[:2])),
            "final_mode": mode, "link": link}


def tracking_from_log(path, windows: dict) -> dict:
    """Per vehicle: RMSE of the estimate against the setpoint over windows[id] (vehicle
    us), from the flight log; the setpoint at the estimate's time (nearest ms)."""
    from gcs.flight_log import series

    _, est, sp = series(path, set(windows))
    out = {}
    for vid, (t0, t1) in windows.items():
        es, se = est.get(vid, {}), sp.get(vid, {})
        keys = sorted(k for k in es if t0 // 1000 <= k <= t1 // 1000)
        sp_keys = np.array(sorted(se), dtype=np.int64)
        d = []
        for k in keys:
            if len(sp_keys) == 0:
                break
            j = int(np.clip(np.searchsorted(sp_keys, k), 1, len(sp_keys) - 1))
            near = sp_keys[j] if abs(sp_keys[j] - k) < abs(sp_keys[j - 1] - k) else sp_keys[j - 1]
            if abs(near - k) <= 20:  # a setpoint within one 50 Hz period
                d.append(es[k] - se[int(near)])
        rmse = float(np.sqrt(np.mean(np.sum(np.square(d), axis=1)))) if d else math.nan
        out[vid] = {"rmse": rmse, "samples": len(d)}
    return out
