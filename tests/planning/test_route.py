"""Shortest routes around inflated boxes, and job ordering on a mission."""

import json

import numpy as np
import pytest

from gcs import mission
from gcs.cli import main
from gcs.errors import InputError
from gcs.planning import routes as rt
from gcs.planning.order import order_mission


def test_segment_box_hits():
    lo, hi = np.array([[0.0, 0, 0]]), np.array([[1.0, 1, 1]])
    p = np.array([[-1, 0.5, 0.5], [-1, 1.0, 0.5], [-1, 2, 0.5], [0.5, 0.5, -1], [1, 1, -1]])
    q = np.array([[2, 0.5, 0.5], [2, 1.0, 0.5], [2, 2, 0.5], [0.5, 0.5, 0.2], [1, 1, 2]])
    assert rt.segments_hit_boxes(p, q, lo, hi).tolist() == [True, False, False, True, False]


def test_route_around_a_wall_is_shortest():
    # a thin wall from floor to ceiling, open at the ends in y: go round an edge
    lo, hi = np.array([[-0.1, -1.0, 0.0]]), np.array([[0.1, 1.0, 3.0]])
    a, b = np.array([-1.0, 0.0, 1.0]), np.array([1.0, 0.0, 1.0])
    r = rt.shortest_routes([a, b], lo, hi, [-3, -3, 0], [3, 3, 3], spacing=0.1)
    # exact: via the vertical edge at (+-0.1, 1.0): two straight pieces and the top face
    exact = 2 * np.hypot(0.9, 1.0) + 0.2
    assert exact - 1e-9 <= r.length[0, 1] <= exact + 2e-3
    path = r.path(0, 1)
    assert np.allclose(path[0], a) and np.allclose(path[-1], b)
    assert not rt.segments_hit_boxes(path[:-1], path[1:], lo, hi).any()


def test_enclosed_point_unreachable():
    # a job inside a closed ring of walls cannot be reached
    lo = np.array([[-1, -1, 0], [-1, 0.9, 0], [-1, -1, 0], [0.9, -1, 0], [-1, -1, 1.9]], float)
    hi = np.array([[1, -0.9, 2], [1, 1, 2], [-0.9, 1, 2], [1, 1, 2], [1, 1, 2]], float)
    r = rt.shortest_routes([[2.0, 0, 1], [0, 0, 1]], lo, hi, [-3, -3, 0], [3, 3, 2])
    assert np.isinf(r.length[0, 1])
    with pytest.raises(InputError, match="job inner: unreachable"):
        rt.check_reachable("m.json", [None, "inner"], np.array([[2.0, 0, 1], [0, 0, 1]]), lo, hi, [-3, -3, 0], [3, 3, 2], r.length)


def _doc():
    return {
        "version": 1,
        "room": {"min": [-3, -3, 0], "max": [3, 3, 2.5]},
        "start": [-2, 0, 0],
        "return_home": False,
        "jobs": [
            {"id": "far", "position": [2, 0, 1], "priority": 2},
            {"id": "near", "position": [-1, 1, 1], "priority": 1},
            {"id": "mid", "position": [0.5, -2, 1], "priority": 1},
        ],
        "obstacles": [{"id": "wall", "type": "box", "min": [-0.2, -1.5, 0], "max": [0.2, 1.5, 2.5]}],
    }


def test_order_mission_priorities_and_routes(tmp_path):
    p = tmp_path / "m.json"
    p.write_text(json.dumps(_doc()))
    m = mission.load(p)
    o = order_mission(m)
    assert o.order[-1] == "far"  # priority 2 last
    # cost goes around the wall: longer than straight, equal to the routed path length
    i_far = 1 + [j.id for j in m.jobs].index("far")
    path = o.routes.path(0, i_far)
    assert len(path) > 2
    assert o.routes.length[0, i_far] == pytest.approx(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def test_order_job_too_close_to_obstacle_exits_2(tmp_path, capsys):
    d = _doc()
    d["jobs"][1]["position"] = [-0.25, 0.0, 1.0]  # 5 cm from the wall, radius 0.1
    p = tmp_path / "m.json"
    p.write_text(json.dumps(d))
    assert main(["order", str(p), "--json"]) == 2
    err = capsys.readouterr().err
    assert "m.json" in err and "job near" in err


def test_order_cli_json(capsys):
    assert main(["order", "missions/demo.json", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert sorted(doc["order"]) == ["A", "B", "C", "D"]
    assert doc["length_m"] > 0 and doc["solve_ms"] >= 0
    assert main(["order", "missions/demo.json", "--solver", "held-karp", "--json"]) == 0
    exact = json.loads(capsys.readouterr().out)
    assert exact["length_m"] == pytest.approx(doc["length_m"], rel=1e-9)


def test_cli_solver_names_match_library():
    from gcs.commands import order as order_cmd
    from gcs.commands import plan as plan_cmd
    from gcs.planning import tsp

    assert order_cmd.SOLVERS == plan_cmd.SOLVERS == tsp.SOLVERS
    assert order_cmd.DEFAULT_SOLVER == tsp.DEFAULT_SOLVER


def test_order_thesis_blocked_edges_cli(capsys):
    assert main(["order", "missions/scatter30.json", "--edges", "blocked", "--solver", "thesis-ga", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["order"]) == 30
    assert main(["order", "missions/scatter30.json", "--json"]) == 0
    routed = json.loads(capsys.readouterr().out)
    assert routed["length_m"] <= doc["length_m"] + 1e-9  # routes are never longer than blocked lines
    # with low tables most straight lines are blocked: the thesis cost is infinite
    assert main(["order", "missions/two_tables.json", "--edges", "blocked"]) == 2
    assert "infinite" in capsys.readouterr().err
