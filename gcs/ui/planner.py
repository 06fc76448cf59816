"""Adapter from the mission planner (`gcs.planning.plan.plan_mission`) to the Plan tab."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gcs.trajectory import Trajectory


@dataclass
class PlanOutcome:
    """What the Plan tab shows of a plan (made here, by its producer)."""

    order: list[str]
    trajectory: Trajectory
    route: np.ndarray  # (M, 3) the waypoints the trajectory passes through
    timing_ms: dict = field(default_factory=dict)
    feasible: bool = True
    length_m: float = 0.0


def plan_mission(mission, progress=None):
    """Plan a validated mission; InputError (unreachable job, ...) passes through."""
    from gcs.planning.plan import plan_mission as _plan  # heavy: when the first plan is asked

    plan = _plan(mission, progress=progress)
    traj = plan.trajectory
    knots = traj.evaluate(traj.starts, derivatives=0)[0, :, :3]
    dense = traj.evaluate(np.linspace(0.0, traj.duration, max(200, int(traj.duration * 50))), derivatives=0)[0, :, :3]
    length = float(np.sum(np.linalg.norm(np.diff(dense, axis=0), axis=1)))
    if progress is not None:
        progress(1.0, "done")
    timing = {k: v for k, v in plan.timing_ms.items() if k != "total"}
    return PlanOutcome(order=list(plan.order), trajectory=traj, route=knots, timing_ms=timing,
                       feasible=bool(plan.feasible), length_m=length)


@dataclass
class FleetOutcome:
    """What the Plan tab shows of a fleet plan (gcs.planning.fleet_plan.plan_fleet)."""

    vehicles: list  # VehiclePlan, mission order: id, jobs in flying order, trajectory (as flown)
    conflicts: list  # fleet_plan_view.Mark, before deconfliction
    closest: object  # fleet_plan_view.Mark or None: the closest approach as flown
    min_scaled_separation: float
    makespan_s: float
    feasible: bool
    accepted: bool  # feasible and the separation kept (s >= 1.0), as `gcs plan` accepts it
    summary: str
    timing_ms: dict = field(default_factory=dict)
    deconfliction: dict = field(default_factory=dict)  # the planner's report (before, pair, t_s, delays_s, ...)

    @property
    def order(self) -> list[str]:
        return [j for v in self.vehicles for j in v.jobs]

    def job_vehicles(self) -> dict[str, int]:
        """Job id -> index of the vehicle that flies it."""
        return {j: k for k, v in enumerate(self.vehicles) for j in v.jobs}


def plan_fleet_mission(mission, progress=None) -> FleetOutcome:
    """Plan a fleet mission; the conflicts are those of the plans before the delays the
    deconfliction inserted. InputError (a job no vehicle can fly) passes through."""
    from gcs.planning.fleet_plan import plan_fleet
    from gcs.ui.fleet_plan_view import closest_mark, conflict_marks, without_holds

    if progress is not None:
        progress(0.05, f"allocating {len(mission.jobs)} jobs to {len(mission.fleet)} vehicles, then deconflicting")
    fp = plan_fleet(mission)
    ids = [v.id for v in fp.vehicles]
    before = [without_holds(v.trajectory, v.holds) for v in fp.vehicles]
    speed = mission.vehicle.max_speed
    conflicts = conflict_marks(before, ids, mission.separation, speed)
    closest = closest_mark([v.trajectory for v in fp.vehicles], ids, fp.deconfliction)
    accepted = fp.feasible and fp.min_scaled_separation >= 1.0
    delays = fp.deconfliction.get("delays_s", {})
    per = "; ".join(f"{v.id}: {len(v.jobs)} jobs, {v.trajectory.duration:.1f} s"
                    + (f" (waits {delays[v.id]:.1f} s)" if v.id in delays else "") for v in fp.vehicles)
    verdict = "accepted" if accepted else ("**refused**: the vehicles come closer than the separation ellipsoid"
                                           if fp.min_scaled_separation < 1.0 else "**infeasible**")
    summary = (f"**Fleet plan** {verdict}: makespan {fp.makespan_s:.1f} s, smallest scaled separation "
               f"{fp.min_scaled_separation:.2f} (1.0 touches the ellipsoid). {per}.")
    if progress is not None:
        progress(1.0, "done")
    timing = {k: v for k, v in fp.timing_ms.items() if k != "total"}
    return FleetOutcome(fp.vehicles, conflicts, closest, fp.min_scaled_separation, fp.makespan_s, fp.feasible,
                        accepted, summary, timing, fp.deconfliction)
