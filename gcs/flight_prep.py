"""Preparing a flight on vehicles whose commander takes off, hovers and lands by
itself: cut the trajectory's parts on the floor, approach its start from the hover
point, and arm and take off to hover. Used by `gcs fly` and by the Fleet tab of the web
UI, on the simulated (lock-step) clock or the wall clock alike."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gcs.errors import InputError


def approach(traj, hover, speed: float = 0.5):
    """Prepends a rest-to-rest piece from the hover point to the trajectory's start when
    they differ (the core starts the trajectory where it is)."""
    from gcs.trajectory import Trajectory, hermite_piece

    p0 = traj.evaluate([0.0], 0)[0, 0, :3]
    d = float(np.linalg.norm(p0 - hover))
    if d < 0.02:
        return traj
    T = max(1.0, 2.0 * d / speed)
    a = np.zeros((4, 4))
    a[0, :3] = hover
    a[0, 3] = traj.evaluate([0.0], 0)[0, 0, 3]
    b = traj.evaluate([0.0], 3)[:, 0, :]
    piece = hermite_piece(a, b, T)
    c = np.zeros((traj.pieces + 1, 4, 8))
    c[0] = piece
    c[1:, :, : traj.coeffs.shape[2]] = traj.coeffs
    return Trajectory(np.r_[T, traj.durations], c)


def trim_ground(traj, home, h0: float = 0.3):
    """A planned mission starts and ends on the floor at its home; the vehicle takes off
    and lands by itself (commander), so the flown part is where the plan is at least h0
    above home. Returns (trajectory, takeoff height)."""
    t = np.linspace(0.0, traj.duration, int(traj.duration * 200) + 2)
    z = traj.evaluate(t, 0)[0, :, 2] - home[2]
    if z[0] >= 0.2:
        return traj, float(z[0])
    up = np.nonzero(z >= h0)[0]
    if up.size == 0:
        raise InputError(f"the trajectory never climbs {h0} m above its home")
    return traj.restricted(t[up[0]], t[up[-1]]), h0


def check_flyable(pieces, what: str, volume=None) -> None:
    """The vehicle's own acceptance rules (gcs.link.acceptance: finite, inside the
    flight volume (the firmware's default, or `volume` = (lo, hi) as given to the
    vehicle), bounded derivatives, its capacity) on the ground, before anything is sent:
    InputError naming `what`, the piece and the rule."""
    from gcs.link.acceptance import AcceptanceError, check_pieces

    try:
        check_pieces(pieces, volume=volume)
    except AcceptanceError as exc:
        raise InputError(f"{what}: the vehicle would refuse it: {exc}") from None


def check_capacity(vehicle, pieces, what: str) -> int:
    """The trajectory capacity the vehicle tells (gcs.link.upload.query_capacity: never
    assumed), checked against `pieces` before the upload; returns it. InputError names
    `what`, the pieces and the capacity; RuntimeError when the vehicle does not answer."""
    from gcs.link.upload import CAPACITY_PARAM, query_capacity

    cap = query_capacity(vehicle)
    if cap is None:
        raise RuntimeError(f"{what}: no answer to PARAM_REQUEST_READ {CAPACITY_PARAM}")
    if len(pieces) > cap:
        raise InputError(f"{what}: {len(pieces)} pieces, the vehicle's trajectory memory holds {cap}")
    return cap


TAKEOFF_RETRY_S = 0.1  # a vehicle still waiting for its first position fix
AIDING_WAIT_S = 5.0  # UWB at 100 Hz or motion capture gives one in tens of ms
TAKEOFF_SPEED = 0.5  # m/s, about the commander's climb (for a timeout, not a setpoint)


def wait_until(clock, cond, timeout_s: float, step_s: float = 0.05, settle=None) -> bool:
    """Runs the (simulated or wall) clock until cond() holds or timeout_s of it passed."""
    t_end = clock.now_us() + int(timeout_s * 1e6)
    while clock.now_us() < t_end:
        if cond():
            return True
        clock.wait(step_s)
        if settle:
            settle()
    return cond()


def arm_and_take_off(vehicles: dict, heights: dict, clock, settle=None) -> None:
    """Arms every vehicle, sends each its takeoff to heights[id], and waits until all
    hover. A takeoff the vehicle rejects for now (TEMPORARILY_REJECTED: its estimate has
    no live aiding yet) is asked again every TAKEOFF_RETRY_S for up to
    AIDING_WAIT_S of the clock. RuntimeError names the vehicle that refused or did not
    get there."""
    from gcs.link import dialect

    d = dialect.load()
    for vid, v in vehicles.items():
        if v.arm() != d.MAV_RESULT_ACCEPTED:
            raise RuntimeError(f"vehicle {vid}: arming refused")
    for vid, v in vehicles.items():
        r = v.takeoff(heights[vid])
        t_end = clock.now_us() + int(AIDING_WAIT_S * 1e6)
        while r == d.MAV_RESULT_TEMPORARILY_REJECTED and clock.now_us() < t_end:
            clock.wait(TAKEOFF_RETRY_S)
            r = v.takeoff(heights[vid])
        if r != d.MAV_RESULT_ACCEPTED:
            why = " (no live position aiding)" if r == d.MAV_RESULT_TEMPORARILY_REJECTED else ""
            raise RuntimeError(f"vehicle {vid}: takeoff refused{why}")
    timeout = max(heights.values()) / TAKEOFF_SPEED + 12.0
    if not wait_until(clock, lambda: all(v.mode == "hover" for v in vehicles.values()), timeout, settle=settle):
        raise RuntimeError("vehicles did not reach hover: " + ", ".join(f"{vid}: {v.mode}" for vid, v in vehicles.items()))


HEARTBEAT_PERIOD_S = 0.1  # thirty per link-loss timeout (3 s, fc_params): a lossy link or a
# starved scheduler loses some, not all


@dataclass
class FlightPlan:
    """What each vehicle flies: the trajectory from its hover point, its home, the
    takeoff height and the uploaded pieces."""

    trajectory: object  # gcs.trajectory.Trajectory, from the hover point of vehicle 1
    homes: list
    offsets: list
    height: float
    pieces: dict  # vehicle id -> [gcs.link.upload.Piece], the whole flight
    parts: list = None  # [(a, b)]: the uploads, pieces [a, b) each (gcs.flight_parts);
    # None: one upload of every vehicle's whole list

    def __post_init__(self):
        if self.parts is None:
            self.parts = [(0, None)]

    def part_pieces(self, k: int, vid: int) -> list:
        a, b = self.parts[k]
        return self.pieces[vid][a:b]

    def part_duration(self, k: int) -> float:
        a, b = self.parts[k]
        return float(np.sum(self.trajectory.durations[a:b]))  # b None: the whole trajectory


def load_trajectory(path: str, seed: int = 0):
    """A trajectory CSV, or a mission JSON planned by gcs.planning. Returns
    (trajectory, home (3,) or None, flight volume ((lo), (hi)) or None: a mission's
    room, which the vehicles then accept trajectories in)."""
    from gcs.trajectory import read_csv

    p = Path(path)
    if not p.exists():
        raise InputError(f"{path}: no such file")
    if p.suffix.lower() == ".json":
        from gcs import mission as mission_mod

        try:
            from gcs.planning.plan import plan_mission
        except ImportError as exc:  # pragma: no cover
            raise InputError(f"{path}: planning is not available ({exc})") from None
        m = mission_mod.load(p)
        plan = plan_mission(m, seed=seed)
        if not plan.feasible:
            raise InputError(f"{path}: the plan is not feasible")
        room = (tuple(map(float, m.room.min)), tuple(map(float, m.room.max)))
        return plan.trajectory, np.asarray(m.start, float), room
    return read_csv(p), None, None


def plan_flight(traj, home0, vehicles: int, what: str = "trajectory", volume=None,
                capacity: int | None = None) -> FlightPlan:
    """Cuts the parts on the floor, adds the approach from the hover point, and makes
    each vehicle's pieces, cut at points of rest into uploads of at most `capacity`
    pieces (default the vehicle's TRAJ_CAPACITY, facts.toml; gcs.flight_parts), each
    checked by the vehicle's own acceptance rules before any is sent (InputError names
    the vehicle and the piece)."""
    from gcs.facts import TRAJ_CAPACITY
    from gcs.flight_parts import split_at_rests
    from gcs.link.upload import pieces_from_trajectory

    p0 = traj.evaluate([0.0], 0)[0, 0, :3]
    if home0 is None:
        home0 = np.array([p0[0], p0[1], 0.0])
    traj, height = trim_ground(traj, home0)
    offsets = [np.array([float(i), 0.0, 0.0]) for i in range(vehicles)]
    homes = [home0 + o for o in offsets]
    flown = approach(traj, home0 + [0, 0, height])
    parts = split_at_rests(flown, capacity or TRAJ_CAPACITY, what)
    pieces = {}
    for i in range(vehicles):
        hover = homes[i] + [0, 0, height]
        pieces[i + 1] = pieces_from_trajectory(approach(traj.shifted(offsets[i]), hover))
        for k, (a, b) in enumerate(parts):
            where = f" (upload {k + 1} of {len(parts)}: pieces {a}..{b - 1})" if len(parts) > 1 else ""
            check_flyable(pieces[i + 1][a:b], f"{what}: vehicle {i + 1}{where}", volume)
    return FlightPlan(flown, homes, offsets, height, pieces, parts)
