"""Job ordering for a mission: edge costs from the shortest collision-free routes
(part 3 of issue 3) in 3D, then a TSP solver from `gcs.planning.tsp`.

The tour starts at the take-off point (`flight_height` above `start`, contract) and
returns there when `return_home`. Dwell times add the same amount to every order, so
they do not change the ordering.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from gcs.errors import InputError
from gcs.mission import Mission
from gcs.planning import routes as rt
from gcs.planning import tsp

EDGE_MODES = ("route", "blocked")


@dataclass
class Ordering:
    order: list[str]  # job ids in visiting order
    indices: list[int]  # the same as indices into mission.jobs
    length_m: float  # take-off point -> jobs (-> take-off point if return_home)
    solve_ms: float
    solver: str
    routes: rt.Routes  # points: [take-off, job 0, job 1, ...]
    route_ms: float


def inflated_obstacles(m: Mission, margin: float = rt.DEFAULT_MARGIN):
    pad = m.vehicle.radius + margin
    if not m.obstacles:
        return np.zeros((0, 3)), np.zeros((0, 3))
    lo = np.array([o.min for o in m.obstacles])
    hi = np.array([o.max for o in m.obstacles])
    return rt.inflate(lo, hi, pad)


def order_mission(
    m: Mission, solver: str = tsp.DEFAULT_SOLVER, seed: int = 0, edges: str = "route",
    margin: float = rt.DEFAULT_MARGIN,
) -> Ordering:
    if edges not in EDGE_MODES:
        raise ValueError(f"edges must be one of {EDGE_MODES}")
    lo, hi = inflated_obstacles(m, margin)
    points = np.vstack([m.takeoff_point] + [j.position for j in m.jobs])
    t0 = time.perf_counter()
    r = rt.shortest_routes(points, lo, hi, m.room.min, m.room.max)
    route_ms = (time.perf_counter() - t0) * 1e3
    if len(lo) and rt.points_in_boxes(points[:1], lo, hi).any():
        raise InputError(f"{m.source}: start: the take-off point {points[0].tolist()} is too close to an obstacle")
    rt.check_reachable(m.source, [None] + [j.id for j in m.jobs], points, lo, hi, m.room.min, m.room.max, r.length)
    if edges == "route":
        cost = r.length
    else:  # thesis 3.2: straight lines, infinite cost through an obstacle
        cost = tsp.euclidean_cost(points)
        n = len(points)
        iu, ju = np.triu_indices(n, 1)
        hit = rt.segments_hit_boxes(points[iu], points[ju], lo, hi)
        cost[iu[hit], ju[hit]] = np.inf
        cost[ju[hit], iu[hit]] = np.inf
    prio = [j.priority for j in m.jobs]
    n_jobs = len(m.jobs)
    if solver == "held-karp" and n_jobs + 1 > tsp.HELD_KARP_MAX_NODES:
        raise InputError(f"{m.source}: held-karp handles at most {tsp.HELD_KARP_MAX_NODES - 1} jobs, this mission has {n_jobs}")
    tsp.warm_up(solver)
    res = tsp.solve(cost, prio, closed=m.return_home, solver=solver, seed=seed)
    if not np.isfinite(res.cost):
        raise InputError(f"{m.source}: no order avoids the obstacles with straight edges (thesis cost is infinite)")
    idx = [v - 1 for v in res.order]
    return Ordering([m.jobs[i].id for i in idx], idx, res.cost, res.solve_ms, res.solver, r, route_ms)
