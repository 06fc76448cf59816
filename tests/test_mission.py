"""Mission files v1: load, validate (errors name file and field), atomic save."""

import json
import os
from pathlib import Path

import numpy as np
import pytest

from gcs import mission
from gcs.errors import InputError

MISSIONS = sorted(Path(__file__).resolve().parent.parent.joinpath("missions").glob("*.json"))


def base():
    return {
        "version": 1,
        "name": "t",
        "room": {"min": [-2, -2, 0], "max": [2, 2, 2]},
        "start": [0, 0, 0],
        "jobs": [{"id": "A", "position": [1, 1, 1]}, {"id": "B", "position": [-1, 1, 1], "priority": 2, "dwell": 1.5}],
        "obstacles": [{"id": "box", "type": "box", "min": [-0.5, -1.5, 0], "max": [0.5, -1.0, 1]}],
    }


def write(tmp_path, doc, name="m.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_examples_load():
    names = {p.name for p in MISSIONS}
    assert {"demo.json", "scatter30.json", "two_tables.json", "warehouse.json"} <= names
    for p in MISSIONS:
        m = mission.load(p)
        assert m.jobs
    w = mission.load([p for p in MISSIONS if p.name == "warehouse.json"][0])
    assert len(w.jobs) == 40
    assert len({j.priority for j in w.jobs}) == 3
    assert len({j.position[2] for j in w.jobs}) == 3
    s = mission.load([p for p in MISSIONS if p.name == "scatter30.json"][0])
    assert len(s.jobs) == 30 and len({j.priority for j in s.jobs}) == 2 and len(s.obstacles) == 1


def test_defaults(tmp_path):
    m = mission.load(write(tmp_path, base()))
    a = m.job("A")
    assert a.priority == 1 and a.dwell == 0.0
    assert m.vehicle.params == "crazyflie2" and m.return_home is False
    np.testing.assert_allclose(m.takeoff_point, [0, 0, 1.0])


@pytest.mark.parametrize(
    "mutate, needle",
    [
        (lambda d: d["jobs"][1].update(position=[1, 2]), "jobs[1].position: expected 3 numbers"),
        (lambda d: d["jobs"][1].update(position=[1, "x", 2]), "jobs[1].position: expected 3 numbers"),
        (lambda d: d["jobs"][1].update(id="A"), "jobs[1].id: duplicate job id 'A'"),
        (lambda d: d["jobs"][0].update(position=[3, 0, 1]), "jobs[0].position: job A: [3.0, 0.0, 1.0] is outside the room"),
        (lambda d: d["jobs"][0].update(position=[0, -1.2, 0.5]), "jobs[0].position: job A is inside obstacle box"),
        (lambda d: d["obstacles"][0].update(min=[0.6, -1.5, 0]), "obstacles[0]: min must be < max"),
        (lambda d: d["room"].update(max=[2, 2, 0]), "room: min must be < max"),
        (lambda d: d["jobs"][0].update(priority=0), "jobs[0].priority: job A: expected an integer >= 1"),
        (lambda d: d["jobs"][0].update(dwell=-1), "jobs[0].dwell"),
        (lambda d: d.update(version=2), "version: unsupported version 2"),
        (lambda d: d.pop("jobs"), "jobs: missing"),
        (lambda d: d.update(start=[0, 0, -1]), "start: [0.0, 0.0, -1.0] is outside the room"),
        (lambda d: d.update(vehicle={"radius": "big"}), "vehicle.radius: expected a finite number"),
    ],
)
def test_errors_name_file_and_field(tmp_path, mutate, needle):
    doc = base()
    mutate(doc)
    p = write(tmp_path, doc)
    with pytest.raises(InputError) as e:
        mission.load(p)
    assert str(e.value).startswith(str(p) + ": ")
    assert needle in str(e.value)


def test_bad_json_names_line(tmp_path):
    p = tmp_path / "bad.json"
    p.write_text('{"version": 1,\n "room": }')
    with pytest.raises(InputError, match=r"bad.json: line 2"):
        mission.load(p)


def test_save_roundtrip_atomic(tmp_path, monkeypatch):
    m = mission.load(write(tmp_path, base()))
    out = tmp_path / "out.json"
    mission.save(out, m)
    m2 = mission.load(out)
    assert mission.to_dict(m2) == mission.to_dict(m)
    # a failure half-way leaves the old file untouched and no temporary behind
    before = out.read_text()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        mission.save(out, m)
    assert out.read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json", "out.json"]
