"""Fleet missions end to end (issue 14): the mission fields and their errors, `gcs plan
-o DIR` on missions/fleet3.json (3 vehicles, 30 jobs, 2 classes, 2 obstacles), the
endurance, and the fleet flown in lock-step SITL (real SITL processes, bridges, Zenoh),
one vehicle per entry from its home, started in sync."""

import copy
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs import mission as mission_io
from gcs.errors import InputError
from gcs.trajectory import read_csv

REPO = Path(__file__).resolve().parents[2]
FLEET3 = REPO / "missions" / "fleet3.json"
pytestmark = pytest.mark.timeout(300)


def _doc():
    return json.loads(FLEET3.read_text())


@pytest.mark.parametrize("edit,field,words", [
    (lambda d: d["fleet"][1].update(home=[1.1, 0.5, 0.0]), "fleet[1].home", "scaled separation"),
    (lambda d: d["fleet"][1].update(id="cf1"), "fleet[1].id", "duplicate vehicle id"),
    (lambda d: d["fleet"][0].update(id="../x"), "fleet[0].id", "file"),
    (lambda d: d["fleet"][2].update(home=[9.0, 0.5, 0.0]), "fleet[2].home", "outside the room"),
    (lambda d: d["fleet"][0].update(params="nope"), "fleet[0].params", "unknown parameter set"),
    (lambda d: d["jobs"][0].update(vehicle="cf9"), "jobs[0].vehicle", "no vehicle 'cf9'"),
    (lambda d: d.update(separation={"horizontal": -1}), "separation.horizontal", ">"),
    (lambda d: d.update(separation={"vertical": 11}), "separation.vertical", "limit of 10"),
    (lambda d: d["vehicle"].update(endurance_s=5000), "vehicle.endurance_s", "limit of 4000"),
    (lambda d: d.update(fleet=[]), "fleet", "non-empty"),
])
def test_bad_fleet_fields_name_the_field(edit, field, words):
    d = _doc()
    edit(d)
    with pytest.raises(InputError) as e:
        mission_io.from_dict(d, "f.json")
    assert f"f.json: {field}:" in str(e.value) and words in str(e.value)


def test_without_fleet_nothing_changes():
    d = _doc()
    for k in ("fleet", "separation"):
        d.pop(k)
    d["jobs"][3].pop("vehicle")
    d["vehicle"].pop("endurance_s")
    m = mission_io.from_dict(d, "f.json")
    assert m.fleet is None and "fleet" not in mission_io.to_dict(m)
    assert mission_io.to_dict(m) == mission_io._to_dict_v1(m)
    full = mission_io.from_dict(_doc(), "f.json")
    again = mission_io.from_dict(mission_io.to_dict(full), "f.json")
    assert [v.id for v in again.fleet] == ["cf1", "cf2", "cf3"] and again.jobs[3].vehicle == "cf2"


def _gcs(*args, timeout=240):
    return subprocess.run([sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True, cwd=REPO,
                          timeout=timeout)


@pytest.fixture(scope="module")
def fleet_plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("fleet") / "plan"
    r = _gcs("plan", str(FLEET3), "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), out


def test_fleet_plan_shares_the_jobs_and_keeps_separation(fleet_plan):
    doc, out = fleet_plan
    m = mission_io.load(FLEET3)
    assert set(doc["vehicles"]) == {"cf1", "cf2", "cf3"}
    flown = [j for v in doc["vehicles"].values() for j in v["jobs"]]
    assert sorted(flown) == sorted(j.id for j in m.jobs)  # every job, exactly once
    prio = {j.id: j.priority for j in m.jobs}
    for vid, v in doc["vehicles"].items():
        pr = [prio[j] for j in v["jobs"]]
        assert pr == sorted(pr), vid
        assert v["trajectory"] == str(out / f"{vid}.csv") and v["feasible"]
        traj = read_csv(v["trajectory"])
        assert traj.duration == pytest.approx(v["duration_s"], abs=1e-5)
        home = np.array(next(f.home for f in m.fleet if f.id == vid))
        ends = traj.evaluate([0.0, traj.duration], 0)[0, :, :3]
        assert np.allclose(ends, home + [0, 0, m.flight_height], atol=1e-6)  # take-off point and back
        assert v["duration_s"] + m.flight_height / 0.5 <= 330.0
    assert "J04" in doc["vehicles"]["cf2"]["jobs"]  # bound to cf2
    assert doc["makespan_s"] == pytest.approx(max(v["duration_s"] for v in doc["vehicles"].values()))
    assert doc["min_scaled_separation"] >= 1.0
    assert doc["class_done_s"]["1"] < doc["class_done_s"]["2"] <= doc["makespan_s"]
    assert set(doc["timing_ms"]) >= {"route", "allocate", "minsnap", "deconflict", "total"}
    # the written trajectories, checked independently: pairwise at 1 cm of path
    from gcs.planning.deconflict import check

    rep = check([read_csv(v["trajectory"]) for v in doc["vehicles"].values()], m.separation, m.vehicle.max_speed)
    assert rep["min_scaled_separation"] == pytest.approx(doc["min_scaled_separation"], abs=1e-6)


def test_endurance_refusals_write_nothing(tmp_path):
    d = _doc()
    d["vehicle"]["endurance_s"] = 45.0
    f = tmp_path / "short.json"
    f.write_text(json.dumps(d))
    r = _gcs("plan", str(f), "-o", str(tmp_path / "out"), "--json")
    assert r.returncode == 2 and "vehicle.endurance_s" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists()
    # one vehicle: a plan longer than the stated endurance is refused, naming its duration
    single = copy.deepcopy(_doc())
    for k in ("fleet", "separation"):
        single.pop(k)
    single["jobs"][3].pop("vehicle")
    single["vehicle"]["endurance_s"] = 60.0
    f1 = tmp_path / "single.json"
    f1.write_text(json.dumps(single))
    r = _gcs("plan", str(f1), "-o", str(tmp_path / "one.csv"), "--json")
    assert r.returncode == 2 and "vehicle.endurance_s" in r.stderr and "lasts" in r.stderr, r.stderr
    assert "60 s" in r.stderr and not (tmp_path / "one.csv").exists()


def test_fleet_flies_in_lockstep_sitl(tmp_path):
    from gcs.flight import fly
    from gcs.flight_log import series

    log = tmp_path / "fleet.tlog"
    r = fly(str(FLEET3), lockstep=True, log=str(log), seed=3)
    assert set(r["vehicles"]) == {"1", "2", "3"}
    assert [r["fleet"][k]["id"] for k in ("1", "2", "3")] == ["cf1", "cf2", "cf3"]
    assert r["start_skew_ms"] <= 1.0
    m = mission_io.load(FLEET3)
    for k, v in r["vehicles"].items():
        home = m.fleet[int(k) - 1].home
        assert v["home"] == pytest.approx(list(home))
        assert v["tracking_rmse_m"] < 0.05, (k, v["tracking_rmse_m"])
        assert v["home_error_m"] < 0.1 and v["final_mode"] == "idle"
    # flown separation, from the log's true positions on the shared start
    truth, _, _ = series(log, {1, 2, 3})
    starts = {int(k): v["start_us"] // 1000 for k, v in r["vehicles"].items()}
    span = int(r["makespan_s"] * 1000)
    common = [t for t in range(0, span, 20) if all(starts[v] + t in truth[v] for v in (1, 2, 3))]
    assert len(common) > 0.9 * span / 20
    P = {v: np.array([truth[v][starts[v] + t] for t in common]) for v in (1, 2, 3)}
    worst = min(float(m.separation.scaled(P[a] - P[b]).min()) for a, b in ((1, 2), (1, 3), (2, 3)))
    assert worst >= 0.9, worst  # the plan's >= 1.0, less centimetres of tracking
