"""The planner's speed-ups (issue 15) keep its results: seeded plans against the
trajectories the planner gave before them, and the compiled route search against
scipy's Dijkstra on the same visibility graph.

tests/data/plan_regression.npz holds the durations and coefficients planned by the
code before the speed-ups (scipy.sparse.csgraph.dijkstra from every point, one
trajectory evaluation per job, one half-space at a time) for the missions below;
tests/data/plan_regression_orders.json holds the job orders of those plans (the test
plans in that order: see stored_order). tests/data/plan_regression_200.json is the 200-job mission of `gcs bench plan` (seed
15), stored so that a change of the generator does not move it. The warehouse and
two_tables have exactly tied routes (mirror-symmetric boxes), the case where the
search's queue decides which route is taken. The plans are compared as planned for a
memory without limit: the rests added for the vehicle's memory (rests_within_capacity)
came after, and change scatter30 and the 200-job mission by design.
"""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from gcs import mission
from gcs.planning import routes as rt
from gcs.planning.order import inflated_obstacles
from gcs.planning import plan as plan_module
from gcs.planning.plan import plan_mission

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
MISSIONS = {
    "missions/warehouse.json": ROOT / "missions" / "warehouse.json",
    "missions/two_tables.json": ROOT / "missions" / "two_tables.json",
    "missions/scatter30.json": ROOT / "missions" / "scatter30.json",
    "plan_regression_200.json": DATA / "plan_regression_200.json",
}


@pytest.fixture(scope="module")
def reference():
    return np.load(DATA / "plan_regression.npz")


@pytest.fixture
def stored_order(monkeypatch):
    """The job order the planner chose when the reference was stored (the TSP solver has
    improved since, and on tied or near-tied routes chooses another order): the test is
    of the trajectory code, the ordering has tests of its own (test_tsp.py)."""
    orders = json.loads((DATA / "plan_regression_orders.json").read_text())
    real = plan_module.order_mission

    def order_as_stored(name):
        def order(m, *args, **kw):
            o = real(m, *args, **kw)
            ids = orders[name]
            idx = [next(i for i, j in enumerate(m.jobs) if j.id == jid) for jid in ids]
            return dataclasses.replace(o, order=list(ids), indices=idx)
        monkeypatch.setattr(plan_module, "order_mission", order)

    return order_as_stored


@pytest.mark.parametrize("name", list(MISSIONS))
def test_plan_is_the_one_planned_before(name, reference, stored_order):
    stored_order(name)
    plan = plan_mission(mission.load(MISSIONS[name]), capacity=10**6)  # no rests for the memory: as before
    d_ref, c_ref = reference[name + "|durations"], reference[name + "|coeffs"]
    traj = plan.trajectory
    assert traj.coeffs.shape == c_ref.shape, "a different number of pieces: another route or order"
    assert np.abs(traj.durations - d_ref).max() < 1e-9
    scale = np.maximum(1.0, np.abs(c_ref))
    assert (np.abs(traj.coeffs - c_ref) / scale).max() < 1e-9
    assert plan.feasible


def _scipy_routes(points, lo, hi, m):
    """The route search as it was: scipy's Dijkstra from every point over the graph."""
    nodes = rt.graph_nodes(lo, hi, m.room.min, m.room.max, 0.25)
    allp = np.vstack([points, nodes])
    iu, ju, w = rt._visible_edges(allp, lo, hi)
    w = np.maximum(w, 1e-12)
    n = len(allp)
    g = csr_matrix((np.r_[w, w], (np.r_[iu, ju], np.r_[ju, iu])), shape=(n, n))
    dist, pred = dijkstra(g, directed=False, indices=np.arange(len(points)), return_predecessors=True)
    return rt.Routes(points, nodes, dist[:, : len(points)], pred)


@pytest.mark.parametrize("name", ["missions/warehouse.json", "missions/two_tables.json", "plan_regression_200.json"])
def test_routes_are_scipys(name):
    m = mission.load(MISSIONS[name])
    lo, hi = inflated_obstacles(m)
    points = np.vstack([m.takeoff_point] + [j.position for j in m.jobs])
    new = rt.shortest_routes(points, lo, hi, m.room.min, m.room.max)
    old = _scipy_routes(points, lo, hi, m)
    assert np.array_equal(np.isfinite(new.length), np.isfinite(old.length))
    fin = np.isfinite(old.length)
    assert np.abs(new.length[fin] - old.length[fin]).max() < 1e-12
    n = len(points)
    for i in range(n):
        for j in range(n):
            if i != j:
                assert np.array_equal(new.path(i, j), old.path(i, j)), (name, i, j)


def test_mirror_tie_takes_scipys_route():
    # two jobs either side of a box, mirror-symmetric: round its left or right side
    # are the same length to the last bit; the search must take the route scipy takes
    lo, hi = np.array([[-0.5, -0.5, 0.0]]), np.array([[0.5, 0.5, 3.0]])
    points = np.array([[0.0, -2.0, 1.0], [0.0, 2.0, 1.0], [0.0, 2.5, 1.0], [3.0, 0.0, 1.0]])
    m = type("M", (), {"room": type("R", (), {"min": np.array([-4.0, -4, 0]), "max": np.array([4.0, 4, 3])})})()
    new = rt.shortest_routes(points, lo, hi, m.room.min, m.room.max)
    old = _scipy_routes(points, lo, hi, m)
    assert new._full[:3].all()  # the tied points were searched again
    for i in range(4):
        for j in range(4):
            if i != j:
                assert np.array_equal(new.path(i, j), old.path(i, j))


def test_compiled_visibility_is_the_slab_test():
    # segments between random points, the box corners and points on its faces
    # (grazing contacts), against the vectorised slab test of segments_hit_boxes
    rng = np.random.default_rng(3)
    lo, hi = np.array([[0.0, 0, 0], [2.0, -1, 0]]), np.array([[1.0, 1, 1], [3.0, 0.5, 2]])
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    allp = np.vstack([rng.uniform(-1, 4, (60, 3)), corners, [[0.5, 1.0, 0.5], [0.5, 0.5, 1.0], [1.0, 0.2, 0.7]]])
    W = rt._kernels().visibility_lengths(allp, lo, hi)
    iu, ju = np.triu_indices(len(allp), 1)
    hit = rt.segments_hit_boxes(allp[iu], allp[ju], lo, hi)
    assert 0 < hit.sum() < len(hit)
    assert np.array_equal(~np.isfinite(W[iu, ju]), hit)
    assert np.array_equal(W[iu, ju][~hit], np.maximum(np.linalg.norm(allp[iu] - allp[ju], axis=1), 1e-12)[~hit])
    assert np.array_equal(W, W.T)
