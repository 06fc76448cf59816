"""A flight longer than the vehicle's trajectory memory (TRAJ_CAPACITY pieces) is cut
at points of rest and flown in parts (gcs.flight_parts), and the planner adds rests
where a leg would not fit (gcs.planning.plan.rests_within_capacity)."""

from pathlib import Path

import numpy as np
import pytest

from gcs import mission
from gcs.errors import InputError
from gcs.facts import TRAJ_CAPACITY
from gcs.flight import fly
from gcs.flight_parts import part, rest_knots, split_at_rests
from gcs.planning.plan import plan_mission
from gcs.trajectory import Trajectory, hermite_piece

REPO = Path(__file__).resolve().parents[1]


def _hops(rests: list[bool], T: float = 1.0) -> Trajectory:
    """Pieces along x through knots 0, 1, 2, ...; knot k (1..K-1) at rest where
    rests[k - 1], else passed at 0.5 m/s; the ends at rest."""
    K = len(rests) + 1
    speed = [0.0] + [0.0 if r else 0.5 for r in rests] + [0.0]
    pieces = []
    for k in range(K):
        a, b = np.zeros((4, 4)), np.zeros((4, 4))
        a[0, :3], b[0, :3] = [0.1 * k, 0, 1], [0.1 * (k + 1), 0, 1]
        a[1, 0], b[1, 0] = speed[k], speed[k + 1]
        pieces.append(hermite_piece(a, b, T))
    return Trajectory(np.full(K, T), np.array(pieces))


def test_rests_are_the_knots_where_the_vehicle_stops():
    traj = _hops([False, True, False, False, True])
    assert rest_knots(traj) == [2, 5]


def test_split_fits_the_capacity_and_cuts_only_at_rests():
    rests = [k % 3 == 2 for k in range(20)]  # a rest every third knot
    traj = _hops(rests)
    parts = split_at_rests(traj, 7)
    assert parts[0][0] == 0 and parts[-1][1] == traj.pieces
    assert all(b0 == a1 for (_, b0), (a1, _) in zip(parts, parts[1:]))  # no piece lost or flown twice
    assert all(b - a <= 7 for a, b in parts)
    assert all(b in rest_knots(traj) for _, b in parts[:-1])
    assert len(parts) == 4  # 21 pieces, cuts at 6, 12, 18: the greedy's longest parts
    joined = np.concatenate([part(traj, a, b).coeffs for a, b in parts])
    assert np.array_equal(joined, traj.coeffs)


def test_a_flight_that_fits_is_one_upload():
    traj = _hops([False] * 5)
    assert split_at_rests(traj, 6) == [(0, 6)]


def test_no_rest_where_a_cut_must_go_is_refused_naming_the_pieces():
    traj = _hops([False] * 9)  # 10 pieces, never at rest
    with pytest.raises(InputError, match=r"10 pieces.*holds 4.*pieces 0\.\.3 have no point of rest"):
        split_at_rests(traj, 4)


def test_planner_adds_rests_only_where_the_memory_needs_them():
    """scatter30 (30 jobs without dwell: one leg of 68 pieces) gets a stop so that each
    part fits; two_tables (35 pieces) is planned exactly as without a memory limit."""
    scatter = mission.load(REPO / "missions" / "scatter30.json")
    plan = plan_mission(scatter)
    assert plan.feasible and plan.trajectory.pieces > TRAJ_CAPACITY
    parts = split_at_rests(plan.trajectory, TRAJ_CAPACITY - 1)  # the approach piece rides along
    assert len(parts) == 2 and all(b - a <= TRAJ_CAPACITY - 1 for a, b in parts)
    assert plan.checks["firmware"]["uploads"] == 2
    tables = mission.load(REPO / "missions" / "two_tables.json")
    a, b = plan_mission(tables), plan_mission(tables, capacity=10**6)
    assert np.array_equal(a.trajectory.coeffs, b.trajectory.coeffs)


@pytest.mark.timeout(300)
def test_warehouse_flies_in_two_uploads_and_lands_at_home():
    """The 40-job warehouse (96 pieces) on a 64-piece vehicle, in lock-step: the second
    part is uploaded while the vehicle hovers at the rest the first ended at."""
    r = fly(str(REPO / "missions" / "warehouse.json"), lockstep=True, seed=1)
    v = r["vehicles"]["1"]
    assert r["uploads"] == 2
    assert v["upload_pieces"] > TRAJ_CAPACITY
    modes = v["modes"]
    follows = [i for i, m in enumerate(modes) if m == "follow"]
    assert len(follows) == 2 and modes[follows[0] + 1] == "hover"  # hovered between the parts
    assert v["failsafe_events"] == 0
    assert r["tracking_rmse_m"] <= 0.02
    assert v["samples"] > 50 * 0.9 * r["trajectory_s"]  # both parts' windows were analysed
    assert v["home_error_m"] < 0.05
    assert modes[-1] == "idle"
