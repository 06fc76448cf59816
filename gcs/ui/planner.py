"""Adapter from the mission planner (`gcs.planning.plan.plan_mission`) to the Plan tab."""

from __future__ import annotations

import numpy as np

from gcs.planning.plan import plan_mission as _plan


def plan_mission(mission, progress=None):
    """Plan a validated mission; InputError (unreachable job, ...) passes through."""
    from gcs.ui.plan_panel import PlanOutcome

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
