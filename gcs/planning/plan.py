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


def _waypoints(m: Mission, ordering):
    """[(position, job index or None, rest?)] for the whole flight."""
    seq = [(m.start, None, True), (m.takeoff_point, None, False)]
    prev = 0
    for idx in ordering.indices:
        node = idx + 1
        path = ordering.routes.path(prev, node)
        seq += [(p, None, False) for p in path[1:-1]]
        job = m.jobs[idx]
        seq.append((job.position, idx, job.dwell > 0))
        prev = node
    if m.return_home:
        path = ordering.routes.path(prev, 0)
        seq += [(p, None, False) for p in path[1:-1]]
        seq.append((m.takeoff_point, None, False))
        seq.append((m.start, None, True))
    # the last point is always a rest
    p, j, _ = seq[-1]
    seq[-1] = (p, j, True)
    # drop repeated points (a job at the take-off point, two jobs at one place)
    out = [seq[0]]
    for p, j, r in seq[1:]:
        if np.linalg.norm(np.asarray(p) - np.asarray(out[-1][0])) < 1e-9:
            q, j0, r0 = out[-1]
            out[-1] = (q, j if j is not None else j0, r or r0)
        else:
            out.append((p, j, r))
    return out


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


def plan_mission(m: Mission, solver: str = "auto", seed: int = 0, margin: float = rt.DEFAULT_MARGIN,
                 samples: int = 10, check_rate_hz: float = 100.0, progress=None) -> Plan:
    """progress(fraction, stage), if given, is called as the stages advance (the web
    UI's progress bar)."""
    report = progress or (lambda fraction, stage: None)
    times = {}
    t0 = time.perf_counter()
    report(0.05, "routing around obstacles and ordering the jobs")
    ordering = order_mission(m, solver=solver, seed=seed, margin=margin)
    times["route"] = ordering.route_ms
    times["order"] = ordering.solve_ms
    lo, hi = inflated_obstacles(m, margin)
    seq = _waypoints(m, ordering)
    v_max, a_max = m.vehicle.max_speed, m.vehicle.max_acceleration

    t_ms = time.perf_counter()
    feas_ms = 0.0
    pieces_d, pieces_c, job_times = [], [], {}
    corridor_legs = stretch_rounds = 0
    clock = 0.0
    rest_idx = [i for i, (_, _, r) in enumerate(seq) if r]
    legs = list(zip(rest_idx[:-1], rest_idx[1:]))
    for leg_no, (a, b) in enumerate(legs):
        report(0.2 + 0.6 * leg_no / len(legs), f"minimum-snap leg {leg_no + 1} of {len(legs)}")
        pts = np.array([np.asarray(p, float) for p, _, _ in seq[a : b + 1]])
        seg_len = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        seg_T = np.array([timing.trapezoid_time(L, v_max, a_max) for L in seg_len])
        # two pieces per segment, the middle knot free
        knots = np.empty((2 * len(seg_len) + 1, 3))
        knots[0::2] = pts
        knots[1::2] = 0.5 * (pts[:-1] + pts[1:])
        fixed = np.zeros(len(knots), bool)
        fixed[0::2] = True
        corr = []
        for k in range(len(seg_len)):
            Hh = cor.segment_corridor(pts[k], pts[k + 1], lo, hi, m.room.min, m.room.max)
            corr += [Hh, Hh]
        T = np.repeat(seg_T / 2.0, 2)
        for rnd in range(MAX_STRETCH_ROUNDS + 1):
            leg = ms.Leg(knots, T, fixed, corr)
            c, used = _solve_leg(leg, samples)
            traj, t, d = _evaluate_leg(c, T, 100.0)
            s = timing.limit_scale(d[1, :, :3], d[2, :, :3], v_max, a_max)
            if s > 1.0 + 1e-9:
                T = T * s * (1 + 1e-6)
                traj, t, d = _evaluate_leg(c, T, 100.0)
            tf = time.perf_counter()
            st = flat_states(d[:, :, :3], d[:3, :, 3], m.vehicle.params)
            feas_ms += (time.perf_counter() - tf) * 1e3
            if st.feasible.all():
                break
            bad_pieces = np.unique(traj.locate(t[~st.feasible])[0])
            T = T.copy()
            T[bad_pieces] *= STRETCH
            stretch_rounds += 1
        corridor_legs += int(used)
        for k in range(len(T)):
            pieces_d.append(T[k])
            pieces_c.append(traj.coeffs[k])
        knot_times = clock + np.r_[0.0, np.cumsum(T)][0::2]
        for (p, j, r), tk in zip(seq[a : b + 1], knot_times):
            if j is not None and m.jobs[j].id not in job_times:
                job_times[m.jobs[j].id] = (float(tk), float(tk))
        clock = knot_times[-1]
        # dwell at the rest point that ends the leg: a HOLD piece
        _, jb, _ = seq[b]
        if jb is not None and m.jobs[jb].dwell > 0:
            hold = np.zeros((4, 8))
            hold[:3, 0] = m.jobs[jb].position
            pieces_d.append(m.jobs[jb].dwell)
            pieces_c.append(hold)
            job_times[m.jobs[jb].id] = (float(clock), float(clock + m.jobs[jb].dwell))
            clock += m.jobs[jb].dwell
    traj = Trajectory(np.array(pieces_d), np.array(pieces_c))
    times["minsnap"] = (time.perf_counter() - t_ms) * 1e3 - feas_ms
    times["feasibility"] = feas_ms
    tv = time.perf_counter()
    report(0.85, "verifying clearance, dwell, priorities and feasibility")
    checks = verify(m, traj, ordering.order, job_times, check_rate_hz)
    times["verify"] = (time.perf_counter() - tv) * 1e3
    times["total"] = (time.perf_counter() - t0) * 1e3
    return Plan(traj, ordering.order, all(v["ok"] for v in checks.values()), times, checks, job_times,
                corridor_legs, stretch_rounds)


def box_distance(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(N, B) Euclidean distance from points to boxes (0 inside)."""
    d = np.maximum(np.maximum(lo[None] - p[:, None], 0.0), p[:, None] - hi[None])
    return np.linalg.norm(d, axis=-1)


def verify(m: Mission, traj: Trajectory, order, job_times, rate_hz=100.0) -> dict:
    """The contract of `gcs plan`, checked on the trajectory itself."""
    checks = {}
    # jobs: within 1 cm at their times, in order, held for the dwell
    errs, ordered, held = [], True, True
    last = -1.0
    for jid in order:
        job = m.job(jid)
        ta, tl = job_times[jid]
        ordered &= ta >= last
        last = ta
        tt = np.linspace(ta, tl, 5) if tl > ta else np.array([ta])
        p = traj.evaluate(tt, 0)[0, :, :3]
        errs.append(float(np.linalg.norm(p - job.position, axis=1).max()))
        held &= (tl - ta) >= job.dwell - 1e-9
    prio = [m.job(j).priority for j in order]
    checks["jobs"] = {"ok": max(errs) <= 0.01 and ordered and held, "max_error_m": max(errs)}
    checks["priorities"] = {"ok": all(a <= b for a, b in zip(prio, prio[1:]))}
    # path sampled so that consecutive samples are at most 1 cm apart
    t = np.linspace(0, traj.duration, max(2, int(traj.duration * rate_hz) + 1))
    d = traj.evaluate(t, 4)
    speed = float(np.linalg.norm(d[1, :, :3], axis=1).max())
    n_fine = max(len(t), int(np.ceil(traj.duration * max(speed, 1e-3) / 0.01)) + 1)
    tf = np.linspace(0, traj.duration, n_fine)
    pf = traj.evaluate(tf, 0)[0, :, :3]
    step = float(np.linalg.norm(np.diff(pf, axis=0), axis=1).max()) if n_fine > 1 else 0.0
    if m.obstacles:
        lo = np.array([o.min for o in m.obstacles])
        hi = np.array([o.max for o in m.obstacles])
        clear = float(box_distance(pf, lo, hi).min())
    else:
        clear = float("inf")
    checks["obstacles"] = {"ok": clear >= m.vehicle.radius, "min_clearance_m": clear if np.isfinite(clear) else None,
                           "max_step_m": step}
    inside = np.all((pf >= m.room.min - 1e-9) & (pf <= m.room.max + 1e-9))
    checks["room"] = {"ok": bool(inside)}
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
    checks["limits"] = {"ok": speed <= m.vehicle.max_speed * (1 + 1e-3) + 1e-9
                        and float(np.linalg.norm(d[2, :, :3], axis=1).max()) <= m.vehicle.max_acceleration * (1 + 1e-3) + 1e-9,
                        "max_speed": speed, "max_acceleration": float(np.linalg.norm(d[2, :, :3], axis=1).max())}
    return checks


def _piece_end_derivs(traj: Trajectory) -> np.ndarray:
    """Derivatives 0..4 of pieces 0..K-2 at their own end (left limits), (5, K-1, 3)."""
    K = traj.pieces
    out = np.zeros((5, K - 1, 3))
    n = traj.degree + 1
    for k in range(K - 1):
        T = traj.durations[k]
        for r in range(5):
            row = np.array([ms.falling(i, r) * T ** (i - r) if i >= r else 0.0 for i in range(n)])
            out[r, k] = traj.coeffs[k, :3] @ row
    return out
