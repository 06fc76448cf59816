"""The plan pipeline: order the jobs, route around the obstacles, fit minimum-snap
legs inside corridors, meet the speed/acceleration limits and the flatness
feasibility by time scaling, hold at each job for its dwell, verify the result.

The flight: climb from `start` to the take-off point, visit the jobs in order along
their routes, and (with return_home) come back to the take-off point and descend to
`start`. The trajectory rests at its ends and at every job with a dwell (a HOLD piece,
constant position, follows); between rests it is one min-snap leg, continuous up to
snap. Every route segment is two degree-7 pieces joined at a free knot, which leaves
the cost free parameters even on one-segment legs (a single rest-to-rest degree-7
piece with snap zero at both ends is over-determined).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from gcs import limits
from gcs.errors import InputError
from gcs.flatness import flat_states
from gcs.mission import Mission
from gcs.planning import corridors as cor
from gcs.planning import minsnap as ms
from gcs.planning import routes as rt
from gcs.planning import timing
from gcs.planning.order import inflated_obstacles, order_mission
from gcs.trajectory import Trajectory

STRETCH = 1.25
MAX_STRETCH_ROUNDS = 20


@dataclass
class Plan:
    trajectory: Trajectory
    order: list[str]
    feasible: bool
    timing_ms: dict
    checks: dict = field(default_factory=dict)
    job_times: dict = field(default_factory=dict)  # job id -> (arrive, leave) [s]
    corridor_legs: int = 0
    stretch_rounds: int = 0


@dataclass
class _Build:
    """The trajectory as the legs are appended: pieces, the clock, when each job is."""
    durations: list = field(default_factory=list)
    coeffs: list = field(default_factory=list)
    job_times: dict = field(default_factory=dict)
    clock: float = 0.0
    corridor_legs: int = 0
    stretch_rounds: int = 0
    feasibility_ms: float = 0.0


def _waypoints(m: Mission, ordering):
    """[(position, job indices, rest?)] for the whole flight; points closer than 1 nm
    (a job at the take-off point, several jobs at one place) are one waypoint holding
    all their jobs, in visiting order."""
    seq = [(m.start, [], True), (m.takeoff_point, [], False)]
    prev = 0
    for idx in ordering.indices:
        node = idx + 1
        path = ordering.routes.path(prev, node)
        seq += [(p, [], False) for p in path[1:-1]]
        job = m.jobs[idx]
        seq.append((job.position, [idx], job.dwell > 0))
        prev = node
    if m.return_home:
        path = ordering.routes.path(prev, 0)
        seq += [(p, [], False) for p in path[1:-1]]
        seq.append((m.takeoff_point, [], False))
        seq.append((m.start, [], True))
    return merge_waypoints(seq)


def merge_waypoints(seq):
    """[(point, jobs, rest)] with repeated points merged (their jobs together, a rest if
    either was one); the last point is always a rest."""
    out = [seq[0]]
    for p, jobs, rest in seq[1:]:
        if np.linalg.norm(np.asarray(p) - np.asarray(out[-1][0])) < 1e-9:
            q, jobs0, rest0 = out[-1]
            out[-1] = (q, jobs0 + jobs, rest or rest0)
        else:
            out.append((p, jobs, rest))
    p, jobs, _ = out[-1]
    out[-1] = (p, jobs, True)
    return out


def rests_within_capacity(m: Mission, seq, capacity: int | None = None):
    """The waypoints with a rest (a stop) added where a leg would not fit the vehicle's
    trajectory memory (TRAJ_CAPACITY pieces, facts.toml): a flight longer than the memory
    is flown in parts cut at rests (gcs.flight_parts), so no leg may be longer than a
    part. A leg is two pieces per route segment (_leg_problem); a part also carries the
    approach piece and a HOLD. Unchanged when the whole flight fits one upload."""
    from gcs.facts import TRAJ_CAPACITY

    capacity = capacity or TRAJ_CAPACITY
    holds = sum(1 for job in m.jobs if job.dwell > 0)
    if 2 * (len(seq) - 1) + holds <= capacity - 1:
        return seq
    budget, since, out = capacity - 2, 0, list(seq)
    for i in range(1, len(out)):
        since += 2
        p, jobs, rest = out[i]
        if not rest and since + 2 > budget:
            out[i] = (p, jobs, True)
        if out[i][2]:
            since = 0
    return out


def _check_flight_time(m: Mission, seq) -> None:
    """Refuse, before any min-snap work, a flight that cannot fit one trajectory: the
    rest-to-rest times along the route plus the dwells (a lower bound)."""
    pts = np.array([np.asarray(p, float) for p, _, _ in seq])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    v, a = m.vehicle.max_speed, m.vehicle.max_acceleration
    flight = sum(timing.trapezoid_time(L, v, a) for L in seg) + sum(j.dwell for j in m.jobs)
    if flight > limits.MAX_TRAJECTORY_S:
        raise InputError(f"{m.source}: jobs: the flight would last at least {flight:.0f} s (route at "
                         f"vehicle.max_speed {v:g} m/s plus the dwells), more than the limit of "
                         f"{limits.MAX_TRAJECTORY_S:g} s for one trajectory")


def _check_climb(m: Mission, lo, hi) -> None:
    """The climb from the start to the take-off point (and the descent back) keeps the
    radius plus the routing margin from every obstacle."""
    if len(lo) and rt.segments_hit_boxes(m.start, m.takeoff_point, lo, hi)[0]:
        raise InputError(f"{m.source}: start: the climb from {m.start.tolist()} to the take-off point "
                         f"{m.takeoff_point.tolist()} comes within the vehicle radius plus the routing margin "
                         "of an obstacle")


def _evaluate_leg(c_norm, T, rate_hz):
    traj = _leg_trajectory(c_norm, T)
    t = np.linspace(0.0, traj.duration, max(8, int(traj.duration * rate_hz) + 1))
    return traj, t, traj.evaluate(t, 4)


def _leg_trajectory(c_norm, T):
    phys = ms.to_physical(c_norm, T)
    K, A, n = phys.shape
    coeffs = np.zeros((K, 4, n))
    coeffs[:, :A] = phys
    return Trajectory(T.copy(), coeffs)


def _solve_leg(leg, samples):
    c = ms.solve_equality(leg)
    used_corridor = False
    if leg.corridors is not None and ms.max_violation(leg, c, samples) > 1e-9:
        c, _ = ms.solve_corridor(leg, samples=samples, c0=c)
        used_corridor = True
    return c, used_corridor


def _leg_problem(m: Mission, pts, lo, hi):
    """Knots (two pieces per route segment, the middle knot free), which are fixed, the
    corridors and the first time allocation of one leg."""
    v_max, a_max = m.vehicle.max_speed, m.vehicle.max_acceleration
    seg_len = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    seg_T = np.array([timing.trapezoid_time(L, v_max, a_max) for L in seg_len])
    knots = np.empty((2 * len(seg_len) + 1, 3))
    knots[0::2] = pts
    knots[1::2] = 0.5 * (pts[:-1] + pts[1:])
    fixed = np.zeros(len(knots), bool)
    fixed[0::2] = True
    corr = []
    for k in range(len(seg_len)):
        Hh = cor.segment_corridor(pts[k], pts[k + 1], lo, hi, m.room.min, m.room.max)
        corr += [Hh, Hh]
    return knots, fixed, corr, np.repeat(seg_T / 2.0, 2)


def _fit_leg(m: Mission, knots, fixed, corr, T, samples, build: _Build):
    """Min-snap in the corridors, scaled to the speed and acceleration limits, the
    pieces that flatness finds infeasible stretched until it agrees (or the rounds run
    out: verify reports it)."""
    v_max, a_max = m.vehicle.max_speed, m.vehicle.max_acceleration
    for _ in range(MAX_STRETCH_ROUNDS + 1):
        c, used = _solve_leg(ms.Leg(knots, T, fixed, corr), samples)
        traj, t, d = _evaluate_leg(c, T, 100.0)
        s = timing.limit_scale(d[1, :, :3], d[2, :, :3], v_max, a_max)
        if s > 1.0 + 1e-9:
            T = T * s * (1 + 1e-6)
            traj, t, d = _evaluate_leg(c, T, 100.0)
        tf = time.perf_counter()
        st = flat_states(d[:, :, :3], d[:3, :, 3], m.vehicle.params)
        build.feasibility_ms += (time.perf_counter() - tf) * 1e3
        if st.feasible.all():
            break
        bad_pieces = np.unique(traj.locate(t[~st.feasible])[0])
        T = T.copy()
        T[bad_pieces] *= STRETCH
        build.stretch_rounds += 1
    build.corridor_legs += int(used)
    return traj


def _append_leg(m: Mission, seq_leg, traj: Trajectory, build: _Build) -> None:
    """The leg's pieces, its jobs' times, and a HOLD piece (constant position) per job
    with a dwell at the rest point that ends it."""
    T = traj.durations
    build.durations += list(T)
    build.coeffs += list(traj.coeffs)
    knot_times = build.clock + np.r_[0.0, np.cumsum(T)][0::2]
    for (_, jobs, _), tk in zip(seq_leg, knot_times):
        for j in jobs:
            build.job_times.setdefault(m.jobs[j].id, (float(tk), float(tk)))
    build.clock = float(knot_times[-1])
    for j in seq_leg[-1][1]:
        job = m.jobs[j]
        if job.dwell > 0:
            hold = np.zeros((4, traj.coeffs.shape[2]))
            hold[:3, 0] = job.position
            build.durations.append(job.dwell)
            build.coeffs.append(hold)
            build.job_times[job.id] = (build.clock, build.clock + job.dwell)
            build.clock += job.dwell
        else:
            build.job_times[job.id] = (build.clock, build.clock)


def plan_mission(m: Mission, solver: str = "auto", seed: int = 0, margin: float = rt.DEFAULT_MARGIN,
                 samples: int = 10, check_rate_hz: float = 100.0, progress=None,
                 capacity: int | None = None) -> Plan:
    """progress(fraction, stage), if given, is called as the stages advance (the web
    UI's progress bar). Input the planner cannot serve (a flight too long for one
    trajectory, a climb through an obstacle) is an InputError before the work.
    capacity: the vehicle's trajectory memory in pieces (default TRAJ_CAPACITY), which
    decides where rests are added (rests_within_capacity)."""
    report = progress or (lambda fraction, stage: None)
    times = {}
    t0 = time.perf_counter()
    lo, hi = inflated_obstacles(m, margin)
    _check_climb(m, lo, hi)
    rt.check_graph_size(m.source, len(m.jobs) + 1, lo, hi, m.room.min, m.room.max)
    report(0.05, "routing around obstacles and ordering the jobs")
    ordering = order_mission(m, solver=solver, seed=seed, margin=margin)
    times["route"] = ordering.route_ms
    times["order"] = ordering.solve_ms
    seq = rests_within_capacity(m, _waypoints(m, ordering), capacity)
    _check_flight_time(m, seq)

    t_ms = time.perf_counter()
    build = _Build()
    rest_idx = [i for i, (_, _, r) in enumerate(seq) if r]
    legs = list(zip(rest_idx[:-1], rest_idx[1:]))
    for leg_no, (a, b) in enumerate(legs):
        report(0.2 + 0.6 * leg_no / len(legs), f"minimum-snap leg {leg_no + 1} of {len(legs)}")
        pts = np.array([np.asarray(p, float) for p, _, _ in seq[a : b + 1]])
        knots, fixed, corr, T = _leg_problem(m, pts, lo, hi)
        traj = _fit_leg(m, knots, fixed, corr, T, samples, build)
        _append_leg(m, seq[a : b + 1], traj, build)
    traj = Trajectory(np.array(build.durations), np.array(build.coeffs))
    times["minsnap"] = (time.perf_counter() - t_ms) * 1e3 - build.feasibility_ms
    times["feasibility"] = build.feasibility_ms
    tv = time.perf_counter()
    report(0.85, "verifying clearance, dwell, priorities and feasibility")
    checks = verify(m, traj, ordering.order, build.job_times, check_rate_hz, capacity)
    times["verify"] = (time.perf_counter() - tv) * 1e3
    times["total"] = (time.perf_counter() - t0) * 1e3
    return Plan(traj, ordering.order, all(v["ok"] for v in checks.values()), times, checks, build.job_times,
                build.corridor_legs, build.stretch_rounds)


def box_distance(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(N, B) Euclidean distance from points to boxes (0 inside)."""
    d = np.maximum(np.maximum(lo[None] - p[:, None], 0.0), p[:, None] - hi[None])
    return np.linalg.norm(d, axis=-1)


CHUNK = 100_000  # samples evaluated at once (bounded memory on long flights)


def _fine_path_checks(m: Mission, traj: Trajectory, speed: float, n_min: int) -> tuple[float, float, bool]:
    """(min clearance to the obstacles, max step between samples, all in the room) on
    samples at most about 1 cm apart, evaluated chunk by chunk."""
    n_fine = max(2, n_min, int(np.ceil(traj.duration * max(speed, 1e-3) / 0.01)) + 1)
    lo = np.array([o.min for o in m.obstacles]).reshape(-1, 3)
    hi = np.array([o.max for o in m.obstacles]).reshape(-1, 3)
    clear, step, inside, last = float("inf"), 0.0, True, None
    for k0 in range(0, n_fine, CHUNK):
        tf = np.arange(k0, min(n_fine, k0 + CHUNK)) * (traj.duration / (n_fine - 1))
        pf = traj.evaluate(tf, 0)[0, :, :3]
        if last is not None:
            pf = np.vstack([last, pf])
        last = pf[-1:]
        if len(pf) > 1:
            step = max(step, float(np.linalg.norm(np.diff(pf, axis=0), axis=1).max()))
        if len(lo):
            clear = min(clear, float(box_distance(pf, lo, hi).min()))
        inside &= bool(np.all((pf >= m.room.min - 1e-9) & (pf <= m.room.max + 1e-9)))
    return clear, step, inside


def _job_checks(m: Mission, traj: Trajectory, order, job_times) -> dict:
    """Jobs within 1 cm at their times, in order, held for their dwell; priorities.
    All the jobs' sample times are evaluated in one call."""
    ordered, held = True, True
    last = -1.0
    jobs = {j.id: j for j in m.jobs}
    times, owners = [], []
    for k, jid in enumerate(order):
        job = jobs[jid]
        ta, tl = job_times[jid]
        ordered &= ta >= last
        last = ta
        tt = np.linspace(ta, tl, 5) if tl > ta else np.array([ta])
        times.append(tt)
        owners.append(np.full(len(tt), k))
        held &= (tl - ta) >= job.dwell - 1e-9
    owner = np.concatenate(owners)
    p = traj.evaluate(np.concatenate(times), 0)[0, :, :3]
    target = np.array([jobs[jid].position for jid in order], float)
    err = np.zeros(len(order))
    np.maximum.at(err, owner, np.linalg.norm(p - target[owner], axis=1))
    errs = err.tolist()
    prio = [jobs[j].priority for j in order]
    return {"jobs": {"ok": max(errs) <= 0.01 and ordered and held, "max_error_m": max(errs)},
            "priorities": {"ok": all(a <= b for a, b in zip(prio, prio[1:]))}}


def verify(m: Mission, traj: Trajectory, order, job_times, rate_hz=100.0, capacity: int | None = None) -> dict:
    """The contract of `gcs plan`, checked on the trajectory itself."""
    checks = _job_checks(m, traj, order, job_times)
    t = np.linspace(0, traj.duration, max(2, int(traj.duration * rate_hz) + 1))
    d = traj.evaluate(t, 4)
    speed = float(np.linalg.norm(d[1, :, :3], axis=1).max())
    clear, step, inside = _fine_path_checks(m, traj, speed, len(t))
    checks["obstacles"] = {"ok": clear >= m.vehicle.radius, "min_clearance_m": clear if np.isfinite(clear) else None,
                           "max_step_m": step}
    checks["room"] = {"ok": inside}
    # continuity up to snap at every piece boundary
    starts = traj.starts[1:-1]
    jump = 0.0
    if starts.size:
        left = _piece_end_derivs(traj)
        right = traj.evaluate(starts, 4)[:, :, :3]
        scale = np.maximum(1.0, np.abs(right).max(axis=1, keepdims=True))
        jump = float((np.abs(left - right) / scale).max())
    checks["continuity"] = {"ok": jump <= 1e-6, "max_relative_jump": jump}
    st = flat_states(d[:, :, :3], d[:3, :, 3], m.vehicle.params)
    checks["flatness"] = {"ok": bool(st.feasible.all()), "params": m.vehicle.params,
                          "max_thrust_N": float(st.thrust.max()), "max_rotor_speed": float(st.rotor_speed.max())}
    accel = float(np.linalg.norm(d[2, :, :3], axis=1).max())
    checks["limits"] = {"ok": speed <= m.vehicle.max_speed * (1 + 1e-3) + 1e-9
                        and accel <= m.vehicle.max_acceleration * (1 + 1e-3) + 1e-9,
                        "max_speed": speed, "max_acceleration": accel}
    checks["firmware"] = _firmware_check(traj, capacity)
    return checks


def _firmware_check(traj: Trajectory, capacity: int | None = None) -> dict:
    """Pieces and total within what the flight core accepts (firmware/include/fc_piece.h),
    and the uploads the flight takes: more pieces than the vehicle's memory holds
    (TRAJ_CAPACITY) are flown in parts cut at points of rest (gcs.flight_parts); a
    trajectory with no rest where a cut must go cannot be flown."""
    from gcs.facts import TRAJ_CAPACITY
    from gcs.flight_parts import split_at_rests

    capacity = capacity or TRAJ_CAPACITY
    shortest, longest = float(traj.durations.min()), float(traj.durations.max())
    try:
        uploads = len(split_at_rests(traj, capacity))
    except InputError:
        uploads = None
    ok = (limits.MIN_PIECE_DURATION_S <= shortest and longest <= limits.MAX_PIECE_DURATION_S
          and traj.duration <= limits.MAX_TRAJECTORY_S
          and float(np.abs(traj.coeffs).max()) <= limits.MAX_COEFFICIENT and uploads is not None)
    return {"ok": bool(ok), "shortest_piece_s": shortest, "longest_piece_s": longest, "duration_s": traj.duration,
            "pieces": traj.pieces, "capacity": capacity, "uploads": uploads}


def _piece_end_derivs(traj: Trajectory) -> np.ndarray:
    """Derivatives 0..4 of pieces 0..K-2 at their own end (left limits), (5, K-1, 3)."""
    K = traj.pieces
    n = traj.degree + 1
    c = traj.coeffs[: K - 1, :3]
    powers = traj.durations[: K - 1, None] ** np.arange(n)[None, :]  # (K-1, n)
    out = np.zeros((5, K - 1, 3))
    for r in range(min(5, n)):
        fall = np.array([ms.falling(i, r) for i in range(r, n)], dtype=float)
        out[r] = np.einsum("kai,ki->ka", c[:, :, r:] * fall, powers[:, : n - r])
    return out
