"""`gcs bench allocation`: the fleet allocation (gcs.planning.allocation) against pyvrp,
a state-of-the-art vehicle-routing solver (dev dependency), on seeded instances.

Instances: jobs uniform in a 100 x 100 m square, all vehicles at its centre, closed
routes, no dwell, one priority class, speed 1 (so times are lengths). Per size and
fleet, two figures:

- makespan (the longest route): ours minimises it directly; pyvrp minimises the total
  distance, so its makespan is found by bisection on its route-length cap
  (`max_distance`): the smallest longest route over `--bisections` solves of
  `--pyvrp-seconds` each, between a lower bound (the farthest job and back) and its
  uncapped solution. Its time is the sum of those solves;
- total distance with a route-length cap (1.2 x pyvrp's makespan): both minimise the
  total under the same cap (one pyvrp solve of `--pyvrp-seconds`).

Target (issue 14): within 2 % of pyvrp's makespan at a tenth of its time.
"""

from __future__ import annotations

import time

import numpy as np

from gcs.planning import allocation as al
from gcs.planning import tsp

NAME = "allocation"
HELP = "fleet allocation vs pyvrp: makespan and total distance with a route cap (50/200 jobs, 3/10 vehicles)"
CASES = ((50, 3), (50, 10), (200, 3), (200, 10))
SCALE = 1000  # pyvrp works on integers: mm


def add_arguments(p) -> None:
    p.add_argument("--cases", default=",".join(f"{n}x{v}" for n, v in CASES), help="JOBSxVEHICLES,...")
    p.add_argument("--seed", type=int, default=14)
    p.add_argument("--pyvrp-seconds", type=float, default=None,
                   help="pyvrp's time per solve (default 0.5 s for 50 jobs, 2 s for 200)")
    p.add_argument("--bisections", type=int, default=6, help="pyvrp solves in the makespan bisection")


def instance(n_jobs: int, vehicles: int, seed: int):
    rng = np.random.default_rng(seed + 1000 * n_jobs + vehicles)
    pts = np.vstack([np.full((vehicles, 2), 50.0), rng.uniform(0.0, 100.0, (n_jobs, 2))])
    return pts, tsp.euclidean_cost(pts)


def _pyvrp(dist, n_jobs, vehicles, cap, seconds, seed):
    """(feasible, longest route, total, seconds) of one pyvrp solve."""
    from pyvrp import Model
    from pyvrp.stop import MaxRuntime

    m = Model()
    m.add_depot(m.add_location(x=0, y=0))
    kw = {} if cap is None else {"max_distance": int(cap * SCALE)}
    m.add_vehicle_type(num_available=vehicles, **kw)
    for _ in range(n_jobs):
        m.add_client(m.add_location(x=0, y=0))
    # the depot and the jobs: every vehicle takes off at the centre, so drop the V - 1
    # duplicate take-off rows (kept, they would stand in for V - 1 of the jobs)
    D = np.rint(dist[vehicles - 1:, vehicles - 1:] * SCALE).astype(np.int64)
    assert len(D) == len(m.locations)
    locs = m.locations
    for i, a in enumerate(locs):
        for j, b in enumerate(locs):
            if i != j:
                m.add_edge(a, b, distance=int(D[i, j]))
    t0 = time.perf_counter()
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its penalty warning when a cap is too tight
        res = m.solve(stop=MaxRuntime(seconds), seed=seed, display=False)
    el = time.perf_counter() - t0
    routes = res.best.routes()
    longest = max((r.distance() for r in routes), default=0) / SCALE
    return res.is_feasible(), longest, sum(r.distance() for r in routes) / SCALE, el


def _pyvrp_makespan(dist, n_jobs, vehicles, seconds, bisections, seed):
    ok, best, _, spent = _pyvrp(dist, n_jobs, vehicles, None, seconds, seed)
    lo = float(2 * dist[0, vehicles:].max())
    hi = best
    for _ in range(bisections - 1):
        cap = 0.5 * (lo + hi)
        ok, longest, _, el = _pyvrp(dist, n_jobs, vehicles, cap, seconds, seed)
        spent += el
        if ok:
            best = min(best, longest)
            hi = longest
        else:
            lo = cap
    return best, spent


def _ours(dist, vehicles, objective, cap=np.inf, seed=0):
    n = len(dist)
    inst = al.Instance(dist, np.zeros(n), np.ones(n, np.int64), np.full(n, -1, np.int64), cap, True)
    a = al.allocate(inst, vehicles, objective=objective, seed=seed)
    longest = max(a.finish_s)
    return longest, a.total_length_m, a.solve_ms / 1e3


def _case(n_jobs, vehicles, args) -> dict:
    pts, dist = instance(n_jobs, vehicles, args.seed)
    seconds = args.pyvrp_seconds or (0.5 if n_jobs <= 50 else 2.0)
    single = tsp.solve(dist[vehicles - 1:, vehicles - 1:], closed=True).cost
    p_make, p_time = _pyvrp_makespan(dist, n_jobs, vehicles, seconds, args.bisections, args.seed)
    o_make, o_total_mm, o_time = _ours(dist, vehicles, "makespan", seed=args.seed)
    cap = 1.2 * p_make
    ok, _, p_total, p_total_time = _pyvrp(dist, n_jobs, vehicles, cap, seconds, args.seed)
    _, o_total, o_total_time = _ours(dist, vehicles, "total", cap=cap, seed=args.seed)
    return {
        "jobs": n_jobs, "vehicles": vehicles, "single_route_m": round(single, 3),
        "makespan": {"ours_m": round(o_make, 3), "pyvrp_m": round(p_make, 3),
                     "gap": round(o_make / p_make - 1.0, 4), "ours_s": round(o_time, 3), "pyvrp_s": round(p_time, 3),
                     "time_ratio": round(o_time / p_time, 4),
                     "ours_fraction_of_single": round(o_make / single, 4),
                     "pyvrp_fraction_of_single": round(p_make / single, 4),
                     "target_met": bool(o_make <= 1.02 * p_make and o_time <= 0.1 * p_time)},
        "total_with_cap": {"cap_m": round(cap, 3), "ours_m": round(o_total, 3),
                           "pyvrp_m": round(p_total, 3) if ok else None,
                           "gap": round(o_total / p_total - 1.0, 4) if ok else None,
                           "ours_s": round(o_total_time, 3), "pyvrp_s": round(p_total_time, 3)},
    }


def run(args) -> dict:
    for inst, vehicles in _warm():  # compiles (or loads) the kernels before anything is timed
        al.allocate(inst, vehicles)
        al.allocate(inst, vehicles, objective="total")
    cases = [tuple(int(x) for x in c.split("x")) for c in args.cases.split(",") if c]
    rows = [_case(n, v, args) for n, v in cases]
    return {"cases": rows, "target": "makespan within 2 % of pyvrp's at a tenth of its time",
            "targets_met": sum(r["makespan"]["target_met"] for r in rows), "of": len(rows),
            "seed": args.seed}


def _warm():
    """Instances whose routes take both of the TSP polish's paths (exact up to 12 jobs,
    the heuristic above), so that no compilation lands in a timed solve."""
    out = []
    for n_jobs, vehicles in ((6, 2), (40, 2)):
        _, d = instance(n_jobs, vehicles, 0)
        n = len(d)
        out.append((al.Instance(d, np.zeros(n), np.ones(n, np.int64), np.full(n, -1, np.int64), np.inf, True),
                    vehicles))
    return out
