"""`gcs plan` end to end on the shipped missions: the contract's guarantees, checked
here independently of the planner's own verify() (vehicle parameter set: the
mission's, crazyflie2)."""

import json
from pathlib import Path

import numpy as np
import pytest

from gcs import mission
from gcs.cli import main
from gcs.flatness import preview
from gcs.planning.plan import box_distance, plan_mission
from gcs.trajectory import read_csv

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def planned():
    out = {}
    for name in ("demo", "two_tables", "scatter30", "warehouse"):
        m = mission.load(ROOT / "missions" / f"{name}.json")
        out[name] = (m, plan_mission(m))
    return out


@pytest.mark.parametrize("name", ["demo", "two_tables", "scatter30", "warehouse"])
def test_examples_plan_feasibly(planned, name):
    m, p = planned[name]
    assert p.feasible, p.checks
    tr = p.trajectory
    # jobs: within 1 cm at their times, in order, held for their dwell
    last = -1
    for jid in p.order:
        ta, tl = p.job_times[jid]
        assert ta >= last
        last = ta
        job = m.job(jid)
        assert tl - ta >= job.dwell - 1e-9
        for t in np.linspace(ta, tl, 7):
            assert np.linalg.norm(tr.evaluate(t, 0)[0, 0, :3] - job.position) <= 0.01
    prio = [m.job(j).priority for j in p.order]
    assert prio == sorted(prio)
    assert sorted(p.order) == sorted(j.id for j in m.jobs)
    # path every <= 1 cm: clearance and room
    t = np.linspace(0, tr.duration, 20 * int(tr.duration * 100) + 2)
    x = tr.evaluate(t, 0)[0, :, :3]
    assert np.linalg.norm(np.diff(x, axis=0), axis=1).max() <= 0.01
    if m.obstacles:
        lo = np.array([o.min for o in m.obstacles])
        hi = np.array([o.max for o in m.obstacles])
        assert box_distance(x, lo, hi).min() >= m.vehicle.radius
    assert np.all(x >= m.room.min - 1e-9) and np.all(x <= m.room.max + 1e-9)
    # starts and (return_home) ends at rest on the start
    np.testing.assert_allclose(x[0], m.start, atol=1e-9)
    if m.return_home:
        np.testing.assert_allclose(x[-1], m.start, atol=1e-9)
    # feasible by gcs.flatness at 200 Hz
    _, st = preview(tr, 200.0, m.vehicle.params)
    assert st.feasible.all()


def test_continuity_up_to_snap(planned):
    _, p = planned["two_tables"]
    tr = p.trajectory
    inner = tr.starts[1:-1]
    eps = 1e-6
    jump = tr.evaluate(inner + eps, 4)[:, :, :3] - tr.evaluate(inner - eps, 4)[:, :, :3]
    assert np.abs(jump[:4]).max() < 1e-3
    assert np.abs(jump[4]).max() < 1e-2  # snap continuous (crackle bounded over 2 us)


def test_time_stretching_makes_infeasible_feasible(tmp_path):
    # a very aggressive vehicle limit: the time allocation alone would ask for more
    # thrust than the rotors give; the planner must stretch until flatness agrees
    doc = json.loads((ROOT / "missions" / "demo.json").read_text())
    doc["vehicle"].update(max_speed=20.0, max_acceleration=60.0)
    f = tmp_path / "fast.json"
    f.write_text(json.dumps(doc))
    m = mission.load(f)
    p = plan_mission(m)
    assert p.stretch_rounds > 0
    assert p.feasible and p.checks["flatness"]["ok"]


def test_plan_cli_writes_csv(tmp_path, capsys):
    out = tmp_path / "d.csv"
    assert main(["plan", "missions/demo.json", "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["feasible"] is True and doc["pieces"] > 0
    assert set(doc["timing_ms"]) >= {"order", "route", "minsnap", "feasibility"}
    tr = read_csv(out)
    assert tr.pieces == doc["pieces"]
    assert tr.duration == pytest.approx(doc["duration_s"], abs=1e-5)


def test_plan_cli_bad_input_exit_2(tmp_path, capsys):
    doc = json.loads((ROOT / "missions" / "demo.json").read_text())
    doc["jobs"][2]["position"] = [1, 2]
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(doc))
    assert main(["plan", str(f), "-o", str(tmp_path / "x.csv")]) == 2
    assert "bad.json: jobs[2].position: expected 3 numbers" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()
