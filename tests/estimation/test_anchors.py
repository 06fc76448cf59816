"""The optional `anchors` list of a mission (issue 12): validated with field paths and
limits, saved and read back, Table 6.1 when absent, passed to the SITL (--anchors)."""

import json

import pytest

from gcs import limits, mission
from gcs.errors import InputError
from gcs.estimation import anchors as anchors_mod
from gcs.sitl import UWB_ANCHORS_TABLE_6_1, SitlProcess


def base(**extra):
    doc = {"version": 1, "room": {"min": [-2, -2, 0], "max": [2, 2, 2.5]}, "start": [0, 0, 0],
           "jobs": [{"id": "A", "position": [1, 1, 1]}]}
    doc.update(extra)
    return doc


ANCHORS = [{"id": "N", "position": [0, 2.2, 2.5]}, {"id": "S", "position": [0, -2.2, 0.2]},
           {"id": "E", "position": [2.2, 0, 1.5]}, {"id": "W", "position": [-2.2, 0, 2.0]}]


def test_absent_anchors_are_table_6_1_and_not_written(tmp_path):
    m = mission.from_dict(base())
    assert m.anchors is None
    assert [a["position"] for a in anchors_mod.of_mission(m)] == [list(map(float, p)) for p in UWB_ANCHORS_TABLE_6_1]
    mission.save(tmp_path / "m.json", m)
    assert "anchors" not in json.loads((tmp_path / "m.json").read_text())


def test_anchors_round_trip(tmp_path):
    m = mission.from_dict(base(anchors=ANCHORS))
    assert [a["id"] for a in m.anchors] == ["N", "S", "E", "W"]
    mission.save(tmp_path / "m.json", m)
    back = mission.load(tmp_path / "m.json")
    assert back.anchors == m.anchors
    assert anchors_mod.load(tmp_path / "m.json") == m.anchors  # gcs crlb reads the same


@pytest.mark.parametrize("anchors, match", [
    ([{"id": "A", "position": [0, 0, 1]}, {"id": "A", "position": [1, 0, 1]}], r"anchors\[1\]\.id: duplicate"),
    ([{"id": "A", "position": [0, 0]}], r"anchors\[0\]\.position"),
    ([{"id": "A"}], r"anchors\[0\]\.position: missing"),
    ([{"id": "A", "position": [0, 0, 80]}], r"anchors\[0\]\.position: anchor A is 77.5 m from the room, more than "
                                           r"the limit of 50 m"),
    ([], r"anchors"),
    ("A1", r"anchors"),
    ([{"id": f"A{i}", "position": [0, 0, 1]} for i in range(limits.MAX_ANCHORS + 1)], r"anchors.*16"),
])
def test_bad_anchors_name_the_field(anchors, match):
    with pytest.raises(InputError, match=match):
        mission.from_dict(base(anchors=anchors), source="m.json")


def test_the_mission_anchors_reach_the_sitl():
    m = mission.from_dict(base(anchors=ANCHORS))
    s = SitlProcess(1, 9, sensors="uwb-toa", lockstep=True, anchors=anchors_mod.of_mission(m))
    try:
        i = s.args.index("--anchors")
        assert s.args[i + 1].split(";")[2] == "2.200000,0.000000,1.500000"
        assert s.proc.poll() is None  # the SITL took them (READY)
    finally:
        s.stop()
