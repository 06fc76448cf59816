"""`gcs bench tsp`: the job-ordering solvers on the thesis's Table 3.1 setup.

50 seeded random instances per N, cities uniform in [1, 100]^2, closed tours, no
priorities (as Table 3.1); per N and solver the mean cost, the mean gap to a reference
(exact Held-Karp up to N = 13, above that LKH through `elkai` when installed, else the
best of several long ILS runs), the optimal fraction and the median time. The thesis
GA rows sit beside the numbers printed in Table 3.1. A second table runs the default
solver with three priority classes and checks the class order in every instance.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from gcs.planning import tsp

NAME = "tsp"
HELP = "job ordering: default ILS vs the thesis GA vs exact/LKH references (Table 3.1 setup)"
SIZES = (7, 10, 13, 20, 30, 50, 100, 200, 1000)
LARGE = 500  # N from which --large-instances instances are drawn (LKH takes ~10 s at N = 1000)
# runs per instance from LARGE on (seeds k + 1000 r; fast_tsp, whose runs stop on the clock,
# once at each run's time): on 5 instances one run of each does not resolve 0.02 %
# (N = 1000, fast_tsp's mean over the 5 at 0.73 s: 0.05-0.09 % above LKH in two runs); with
# 3 the 15 runs put the ILS 0.012 % ahead where 154 runs on other instances put it 0.028 +- 0.008 %
# behind: the fast_tsp row gives the paired difference with its standard error (issue 15)
LARGE_REPEATS = 6
# Table 3.1: N -> (t GA [s], J GA [m], J BnB [m])
THESIS_TABLE_3_1 = {
    7: (0.0849, 238, 238), 8: (0.0913, 266, 266), 9: (0.0985, 278, 278), 10: (0.1106, 292, 292),
    11: (0.1138, 300, 300), 12: (0.1324, 305, 305), 13: (0.1402, 326, 326), 20: (0.3155, 401, None),
    30: (1.4472, 504, None), 40: (4.5259, 563, None), 50: (10.9911, 621, None),
}


def add_arguments(p) -> None:
    p.add_argument("--instances", type=int, default=50, help="random instances per N (default 50)")
    p.add_argument("--large-instances", type=int, default=5, help=f"instances per N >= {LARGE} (default 5)")
    p.add_argument("--sizes", type=str, default=",".join(map(str, SIZES)), help="comma-separated N")
    p.add_argument("--seed", type=int, default=2017, help="the instances of size N are drawn from seed [SEED, N]")
    p.add_argument("--repeats", type=_at_least_one, default=None,
                   help=f"runs per instance of each solver (default 1, {LARGE_REPEATS} from N = {LARGE})")
    p.add_argument("--ga-max-n", type=int, default=100,
                   help="largest N for the thesis GA rows (N = 200 takes about 70 s more; default 100)")


def _at_least_one(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def _lkh(c):
    try:
        import elkai
    except ImportError:
        return None
    d = np.rint(c * 1000).astype(int).tolist()  # LKH works on integers: mm resolution
    t = elkai.DistanceMatrix(d).solve_tsp(runs=3)
    return float(sum(c[a, b] for a, b in zip(t[:-1], t[1:])))


def _lkh_classes(c, prio):
    """LKH on the ATSP that allows only class-order transitions (same class, k -> k+1,
    last class -> start) and charges a large penalty for any other edge: with it the
    best tour keeps the class order, so LKH gives a reference for priorities."""
    try:
        import elkai
    except ImportError:
        return None
    cls = np.r_[0, prio]
    K = cls.max()
    ok = (cls[None] == cls[:, None]) | (cls[None] == cls[:, None] + 1) | ((cls[:, None] == K) & (cls[None] == 0))
    cc = np.where(ok, c, c + 20000.0)
    np.fill_diagonal(cc, 0.0)
    t = elkai.DistanceMatrix(np.rint(cc * 100).astype(int).tolist()).solve_tsp(runs=3)[:-1]
    i = t.index(0)
    t = t[i:] + t[:i]
    order = t[1:]
    if not tsp.is_class_ordered(order, {v: prio[v - 1] for v in range(1, len(c))}):
        return None
    return float(sum(c[a, b] for a, b in zip(t, t[1:] + [0])))


def _fast_tsp(c, seconds):
    """fast_tsp (a Rust local-search solver, dev dependency) given `seconds`, one
    thread; its integer distances are the costs scaled to fit 16 bits, handed over as
    a uint16 array: its budget includes reading them, and a list of lists took 15 ms
    of it at N = 1000 (an array 2 ms)."""
    try:
        import fast_tsp
    except ImportError:
        return None
    scale = min(1000.0, 65000.0 / float(c.max()))
    d = np.rint(c * scale).astype(np.uint16)
    t0 = time.perf_counter()
    tour = fast_tsp.find_tour(d, duration_seconds=max(seconds, 1e-3), max_threads=1)
    ms = (time.perf_counter() - t0) * 1e3
    return float(sum(c[tour[i], tour[(i + 1) % len(tour)]] for i in range(len(tour)))), ms


def _peer_row(N, runs, refs, ils, ref_kind, instances):
    """fast_tsp at the ILS's own time on each run (equal time), and the two run by run;
    runs: the instances, repeated; ils: the ILS's (costs, ms) of those runs."""
    ils_costs, ils_ms = ils
    out = [_fast_tsp(c, ms / 1e3) for c, ms in zip(runs, ils_ms)]
    if out[0] is None:
        return {"n": N, "solver": "fast_tsp", "skipped": "fast_tsp not installed (pip install -e '.[dev]')"}
    costs = np.array([o[0] for o in out])
    gap = costs / refs - 1.0
    row = {"n": N, "solver": "fast_tsp (equal time)", "instances": instances, "runs": len(runs),
           "mean_cost": round(float(costs.mean()), 3),
           "reference": ref_kind, "mean_gap_pct": round(100 * float(gap.mean()), 4),
           "max_gap_pct": round(100 * float(gap.max()), 4), "optimal_fraction": round(float(np.mean(gap <= 1e-9)), 3),
           "median_ms": round(float(np.median([o[1] for o in out])), 3)}
    return row | _paired(ils_costs, costs)


def _paired(ils_costs, peer_costs):
    """The ILS against fast_tsp run by run: the mean of (ILS cost / fast_tsp cost - 1) and
    its standard error (negative: the ILS's tours are shorter; none from one run), and in how many runs the
    ILS is shorter, ties and longer. The gaps to the reference differ by less than their
    spread: this is the figure that says which solver is ahead, and how surely."""
    d = 100.0 * (ils_costs / peer_costs - 1.0)
    m = d.size
    stderr = round(float(d.std(ddof=1) / np.sqrt(m)), 4) if m > 1 else None  # JSON has no NaN
    tie = np.abs(d) <= 1e-7
    return {"ils_vs_fast_tsp_pct": round(float(d.mean()), 4), "ils_vs_fast_tsp_stderr_pct": stderr,
            "ils_shorter_tie_longer": f"{int(np.sum((d < 0) & ~tie))}/{int(np.sum(tie))}/{int(np.sum((d > 0) & ~tie))}"}


def _priority_row(N, inst) -> dict:
    """The default solver with three priority classes against exact / LKH-with-penalties."""
    ok, gaps, ms = 0, [], []
    for k, c in enumerate(inst):
        prio = list(np.random.default_rng(k).integers(1, 4, N - 1))
        r = tsp.solve(c, prio, seed=k)  # the default solver
        ok += tsp.is_class_ordered(r.order, {v: prio[v - 1] for v in range(1, N)})
        ms.append(r.solve_ms)
        ref_c = tsp.held_karp(c, prio).cost if N <= 13 else _lkh_classes(c, prio)
        if ref_c is not None:
            gaps.append(r.cost / ref_c - 1)
    pr = {"n": N, "solver": tsp.DEFAULT_SOLVER, "classes": 3, "class_order_held": f"{ok}/{len(inst)}",
          "median_ms": round(float(np.median(ms)), 3), "target": "mean gap <= 0.1 % in <= 50 ms at N = 200"}
    if gaps:
        g = np.array(gaps)
        pr["reference"] = "held-karp (exact)" if N <= 13 else "LKH on the class-order ATSP"
        pr["mean_gap_pct"] = round(100 * float(g.mean()), 4)
        pr["max_gap_pct"] = round(100 * float(g.max()), 4)
        pr["optimal_fraction"] = round(float(np.mean(g <= 1e-9)), 3)
    return pr


def _instances(args, N):
    """The instances of size N, drawn from seed [args.seed, N]: any --sizes gives the same ones."""
    rng = np.random.default_rng([args.seed, N])
    count = args.large_instances if N >= LARGE else args.instances
    return [tsp.euclidean_cost(rng.uniform(1, 100, (N, 2))) for _ in range(count)]


def _references(N, inst):
    """Per instance the reference cost (exact to N = 13, then LKH, else long ILS runs) and its kind."""
    if N <= 13:
        return np.array([tsp.held_karp(c).cost for c in inst]), "held-karp (exact)"
    refs, kind = [], "LKH (elkai, 3 runs)"
    for c in inst:
        r = _lkh(c)
        if r is None:
            r = min(tsp.ils(c, seed=s, iterations=200 * N).cost for s in range(4))
            kind = "best of 4 long ILS runs"
        refs.append(r)
    return np.array(refs), kind


def _solver_row(N, solver, inst, refs, ref_kind, repeats):
    """`solver` on every instance `repeats` times (seeds k + 1000 r): its row, and the runs'
    costs and times."""
    costs, ms, gens = [], [], []
    for rep in range(repeats):
        for k, c in enumerate(inst):
            r = tsp.solve(c, solver=solver, seed=k + 1000 * rep)
            costs.append(r.cost)
            ms.append(r.solve_ms)
            gens.append(r.generations)
    costs = np.array(costs)
    gap = costs / np.tile(refs, repeats) - 1.0
    row = {
        "n": N, "solver": solver, "instances": len(inst), "runs": len(costs), "mean_cost": round(float(costs.mean()), 3),
        "mean_reference": round(float(refs.mean()), 3), "reference": ref_kind,
        "mean_gap_pct": round(100 * float(gap.mean()), 4), "max_gap_pct": round(100 * float(gap.max()), 4),
        "optimal_fraction": round(float(np.mean(gap <= 1e-9)), 3), "median_ms": round(float(np.median(ms)), 3),
    }
    if solver == "thesis-ga":
        row["median_generations"] = int(np.median(gens))
        if N in THESIS_TABLE_3_1:
            t_ga, j_ga, j_bnb = THESIS_TABLE_3_1[N]
            row["thesis_mean_cost"] = j_ga
            row["thesis_mean_s"] = t_ga
            row["thesis_bnb_mean_cost"] = j_bnb
    return row, (costs, ms)


def _size_rows(args, N):
    """The rows of size N: the ILS, fast_tsp at its time, the thesis GA."""
    inst = _instances(args, N)
    refs, ref_kind = _references(N, inst)
    repeats = args.repeats or (LARGE_REPEATS if N >= LARGE else 1)
    rows = []
    for solver in ("ils", "thesis-ga"):
        if solver == "thesis-ga" and N > args.ga_max_n:
            rows.append({"n": N, "solver": solver, "skipped": f"N > --ga-max-n {args.ga_max_n}"})
            continue
        row, runs = _solver_row(N, solver, inst, refs, ref_kind, repeats)
        rows.append(row)
        if solver == "ils" and N > 13:
            rows.append(_peer_row(N, inst * repeats, np.tile(refs, repeats), runs, ref_kind, len(inst)))
    return rows, inst


def run(args) -> dict:
    sizes = [int(s) for s in str(args.sizes).split(",") if s]
    tsp.warm_up()
    rows, prio_rows = [], []
    for N in sizes:
        size_rows, inst = _size_rows(args, N)
        rows += size_rows
        if N >= 10:
            prio_rows.append(_priority_row(N, inst))
    return {
        "setup": f"{args.instances} seeded instances per N ({args.large_instances} from N = {LARGE}; seed "
                 f"[{args.seed}, N]), uniform in [1,100]^2, closed tours, no priorities (thesis Table 3.1); "
                 f"{args.repeats or 1} run(s) per instance ({args.repeats or LARGE_REPEATS} from N = {LARGE}); times "
                 "are single-threaded solve times after warm-up; fast_tsp runs for the ILS's time on each run, and its row "
                 "compares the two run by run (ils_vs_fast_tsp_pct, with its standard error)",
        "load_average_1min": round(os.getloadavg()[0], 2),
        "ils_iterations": f"tsp.default_iterations kicks ({tsp.default_iterations(199, False, 200, True)} at N = 200 with "
                          f"classes, {tsp.default_iterations(199, True, 200, True)} without; double bridge inside a priority segment or, "
                          "with classes, half of them a forced class-boundary move; with one class local (three adjacent blocks of "
                          "<= 200 nodes) but 1 in 16 and accepted within 0.1 mean edge of the best; then exact segment orientation by DP and "
                          "2-opt/Or-opt/Or-3opt/boundary moves (with one class and a closed tour from "
                          f"{tsp.LK3_STEP_MIN_NODES} nodes a Lin-Kernighan step on sequential 3-opt moves, depth 12, on 6 "
                          f"alpha-nearness candidates per node, 7 from {tsp.WIDE_CANDIDATES_MIN_NODES} nodes with "
                          f"{tsp.default_iterations(999, True, 1000, True)} kicks at N = 1000; an open one from "
                          f"{tsp.LK_DEEP_MIN_NODES} nodes a Lin-Kernighan "
                          "move of 2-opt steps; with classes from 500 nodes a sequential 3-opt move), 10 neighbours of the own "
                          "class and 8 of adjacent classes, don't-look bits; one "
                          f"class from {tsp.STRICT_ACCEPT_MIN_JOBS} jobs accepts no worse tour beyond that slack; a closed tour "
                          f"with classes from {tsp.LK3_STEP_MIN_NODES} nodes is solved as one class on penalised costs, "
                          "Chisman 1975)",
        "thesis_ga": "population 2N+60 rounded up to a multiple of 4, eps_h 0.9, eps_d 0.01, window >= 50 generations "
                     "(repaired (3.35); the printed rule stops at generation 0)",
        "rows": rows,
        "priorities": prio_rows,
        "vehicle_params": "none (pure ordering benchmark)",
    }
