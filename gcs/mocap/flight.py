"""A lock-step SITL flight whose position comes from the ground's camera motion capture:
sensor set `mocap-cameras` (the SITL makes no position measurement), the MocapBridge
in the lock-step clock's before_step hook next to the fleet's heartbeats. The same
flight as gcs.flight.fly otherwise (upload, take off, synchronised start, land), with
the truth sent at the cameras' frame rate (telemetry_hz)."""

from __future__ import annotations

import time

from gcs import flight as flight_mod
from gcs.flight_log import open_log
from gcs.mocap.bridge import MocapBridge
from gcs.mocap.system import MocapSystem

FRAME_HZ = 100.0  # a lab's motion capture runs at 100 Hz and more


def fly(traj, *, system: MocapSystem | None = None, seed: int = 1, log: str | None = None,
        overrides: dict | None = None, params: str = "crazyflie2") -> dict:
    """Flies `traj` (a gcs.trajectory.Trajectory) with one vehicle; returns gcs.flight's
    report plus "mocap" (the bridge's figures)."""
    from gcs.fleet import Fleet
    from gcs.sitl import Simulation

    system = system or MocapSystem(seed=seed)
    plan = flight_mod.plan_flight(traj, None, 1, "trajectory", None)
    tlog, tmp = open_log(log)
    ids = [1]
    sim = Simulation(1, sensors="mocap-cameras", params=params, lockstep=True,
                     homes=[tuple(h) for h in plan.homes], seed=seed, overrides=overrides,
                     telemetry_hz=FRAME_HZ)
    fleet = bridge = None
    wall0 = time.perf_counter()
    try:
        fleet = Fleet(listen=[sim.endpoint], tlog=tlog, seed=seed)
        sim.start()
        fleet.wait_for(ids, timeout=30.0)
        bridge = MocapBridge(fleet, ids, system)
        clock = sim.attach(fleet, bridge.hook(flight_mod._lockstep_heartbeats(fleet, ids)))
        flown = flight_mod._fly_plan(sim, fleet, clock, plan, ids, None, 1)
        flown["wall_s"] = time.perf_counter() - wall0
        flown["sim_s"] = clock.now_us() / 1e6
        mocap = bridge.stats()
        bridge.close()
        fleet.close()
        fleet = None
        tlog.close()
        result = {"params": params, "sensors": "mocap-cameras", "lockstep": True, "seed": seed,
                  "log": None if tmp else str(tlog.path)}
        result.update(flight_mod._report(sim, plan, ids, flown, tlog.path, True))
        result["mocap"] = {"vehicle": mocap[1], "solve_ms_mean": mocap["solve_ms_mean"],
                           "cameras": len(system.cameras), "markers": len(system.markers)}
        return result
    finally:
        flight_mod.release(fleet, tlog, tmp, sim.stop)
