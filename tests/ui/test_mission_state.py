"""The browser's mission editing model (no browser needed)."""

import json

import pytest

from gcs.errors import InputError
from gcs.ui.mission_state import MissionState


def _state(tmp_path=None):
    s = MissionState()
    seen = []
    s.subscribe(lambda: seen.append(1))
    return s, seen


def test_new_jobs_continue_the_numbering(tmp_path):
    src = json.load(open("missions/demo.json"))
    src["jobs"][0]["id"] = "J7"
    s = MissionState(src)
    assert s.add_job([0.5, 0.5, 1.0]) == "J8"
    assert s.add_job([0.5, -0.5, 1.0]) == "J9"


def test_edits_validate_and_undo():
    s, seen = _state()
    a = s.add_job([1.0, 1.0, 1.0], priority=2, dwell=1.5)
    s.update_job(a, priority=1, dwell=0.5)
    assert s.jobs()[0]["priority"] == 1 and s.jobs()[0]["dwell"] == 0.5
    with pytest.raises(InputError, match="job J1: .* is outside the room"):
        s.update_job(a, position=[5.0, 0.0, 1.0])
    assert s.jobs()[0]["position"] == [1.0, 1.0, 1.0]  # unchanged
    box = s.add_obstacle([0.0, 1.0, 0.5], [0.6, 0.6, 1.0])
    with pytest.raises(InputError, match="inside obstacle O1"):
        s.add_job([0.0, 1.0, 0.5])
    with pytest.raises(InputError, match="min must be < max"):
        s.update_obstacle(box, size=[0.0, 0.5, 0.5])
    assert len(seen) == 3
    assert s.undo() and s.obstacles() == []
    assert s.undo() and s.jobs()[0]["priority"] == 2
    assert s.undo() and s.jobs() == []
    assert not s.undo()


def test_save_is_atomic_and_load_failure_keeps_current(tmp_path):
    s, _ = _state()
    with pytest.raises(InputError, match="no jobs yet"):
        s.save(tmp_path / "m.json")
    s.add_job([1.0, 0.0, 1.0])
    s.save(tmp_path / "m.json")
    assert json.load(open(tmp_path / "m.json"))["jobs"][0]["id"] == "J1"
    bad = tmp_path / "bad.json"
    doc = json.load(open(tmp_path / "m.json"))
    doc["jobs"][0]["position"] = [1, 2]
    bad.write_text(json.dumps(doc))
    with pytest.raises(InputError, match=r"bad.json: jobs\[0\].position: expected 3 numbers"):
        s.load(bad)
    assert s.jobs()[0]["position"] == [1.0, 0.0, 1.0]
    s.load("missions/two_tables.json")
    assert s.source == "two_tables.json" and s.obstacles()


def test_new_box_goes_where_it_blocks_nothing():
    s = MissionState(json.load(open("missions/demo.json")))
    for _ in range(3):
        c = s.free_spot_for_box([0.4, 0.4, 0.6])
        box = s.add_obstacle(c, [0.4, 0.4, 0.6])
        o = next(o for o in s.obstacles() if o["id"] == box)
        for p in [[0, 0, 0], [0, 0, 1.0]] + [j["position"] for j in s.jobs()]:
            assert not all(o["min"][i] - 0.3 <= p[i] <= o["max"][i] + 0.3 for i in range(3))
    s.mission()  # still valid
