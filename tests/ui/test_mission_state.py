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


def test_listeners_run_outside_the_lock():
    """A view refreshing in a listener may read the mission from another thread (and
    wait there on a lock of its own) without deadlocking against an add in progress."""
    import threading

    s = MissionState(json.load(open("missions/demo.json")))
    from_other_thread = []

    def listener():
        t = threading.Thread(target=lambda: from_other_thread.append(len(s.jobs())))
        t.start()
        t.join(timeout=30.0)
        assert not t.is_alive(), "a listener's reader waited on the state's lock"

    s.subscribe(listener)
    s.add_job([0.5, 0.5, 1.0])
    s.add_obstacle(s.free_spot_for_box([0.3, 0.3, 0.3]), [0.3, 0.3, 0.3])
    assert from_other_thread == [5, 5]


def test_the_selection_fields_each_change_only_their_own_field(tmp_path):
    """Fields typed one after another: each edit applies the value typed into its own
    field, even when a refresh caused by the previous edit has already written the
    other fields back to the mission's values (viser runs callbacks in a thread pool)."""
    import viser

    from gcs.ui.mission_panel import MissionPanel

    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        s = MissionState(json.load(open("missions/demo.json")))
        panel = MissionPanel(server, s, tmp_path)
        job = s.jobs()[0]["id"]
        panel.select_job(job)
        panel._apply_selected(None, "priority", 2)   # its refresh writes dwell and height back
        assert panel.sel_dwell.value == s.jobs()[0]["dwell"]
        panel._apply_selected(None, "dwell", 1.5)    # the typed value, not the field's now
        panel._apply_selected(None, "height", 1.4)
        j = s.jobs()[0]
        assert (j["priority"], j["dwell"], j["position"][2]) == (2, 1.5, 1.4)
        assert (panel.sel_priority.value, panel.sel_dwell.value, panel.sel_height.value) == (2, 1.5, 1.4)
        panel.close()
    finally:
        server.stop()
