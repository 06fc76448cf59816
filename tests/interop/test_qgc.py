"""QGroundControl .plan import/export (gcs.interop.qgc, `gcs mission import|export`).

The plan files in tests/data/qgc/ are written by hand after QGroundControl's documented
plan format (dev guide, "Plan File Format"). Expected local positions are computed here
independently of gcs.geodesy's ECEF path, from the radii of curvature: north =
(M + h) dphi, east = (N + h) cos(phi) dlam, whose error over these few metres is below
0.1 mm (second order, d^2 / R)."""

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs import mission as mission_io
from gcs.errors import InputError
from gcs.geodesy import Origin
from gcs.interop import qgc

DATA = Path(__file__).resolve().parents[1] / "data" / "qgc"
MISSIONS = Path(__file__).resolve().parents[2] / "missions"

# WGS-84, written out again here so the expectation does not reuse gcs.geodesy.
A, F = 6378137.0, 1 / 298.257223563
E2 = F * (2 - F)


def local_first_order(home, lat, lon, rel_alt):
    phi = math.radians(home[0])
    s = math.sin(phi)
    N = A / math.sqrt(1 - E2 * s * s)
    M = A * (1 - E2) / (1 - E2 * s * s) ** 1.5
    h = home[2]
    return np.array([
        (N + h) * math.cos(phi) * math.radians(lon - home[1]),
        (M + h) * math.radians(lat - home[0]),
        rel_alt,
    ])


def gcs(*args):
    return subprocess.run([sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True, timeout=120)


def load_plan(name):
    return json.loads((DATA / name).read_text())


def test_import_waypoints_takeoff_rtl_and_fences():
    plan = load_plan("room_square.plan")
    res = qgc.plan_to_mission(plan, source="room_square.plan")
    d = res.doc
    m = mission_io.from_dict(d, "x")  # the mission loader accepts the result
    home = plan["mission"]["plannedHomePosition"]
    assert d["origin"] == {"lat": home[0], "lon": home[1], "alt": home[2]}
    assert d["start"] == pytest.approx([0, 0, 0], abs=1e-9)
    assert d["flight_height"] == pytest.approx(1.2)
    assert d["return_home"] is True  # MAV_CMD_NAV_RETURN_TO_LAUNCH
    assert m.vehicle.max_speed == pytest.approx(0.8)  # hoverSpeed

    wps = [it for it in plan["mission"]["items"] if it["command"] == 16]
    assert [j.id for j in m.jobs] == [f"WP{it['doJumpId']}" for it in wps]
    assert [j.dwell for j in m.jobs] == [it["params"][0] for it in wps]  # hold time
    assert [j.priority for j in m.jobs] == [1, 2, 3]  # the plan's order is kept
    for j, it in zip(m.jobs, wps):
        p = it["params"]
        rel = p[6] if it["frame"] == 3 else p[6] - home[2]  # frame 0 is AMSL
        assert np.allclose(j.position, local_first_order(home, p[4], p[5], rel), atol=1e-4), j.id

    # inclusion polygon -> room footprint; exclusion polygon and circle -> full-height boxes
    incl = plan["geoFence"]["polygons"][0]["polygon"]
    corners = np.array([local_first_order(home, a, b, 0)[:2] for a, b in incl])
    assert np.allclose(m.room.min[:2], corners.min(axis=0), atol=1e-4)
    assert np.allclose(m.room.max[:2], corners.max(axis=0), atol=1e-4)
    assert m.room.min[2] == 0.0 and m.room.max[2] == pytest.approx(1.5 + qgc.HEADROOM, abs=1e-4)
    assert len(m.obstacles) == 2
    box = plan["geoFence"]["polygons"][1]["polygon"]
    c = np.array([local_first_order(home, a, b, 0)[:2] for a, b in box])
    assert np.allclose(m.obstacles[0].min[:2], c.min(axis=0), atol=1e-4)
    assert np.allclose(m.obstacles[0].max[:2], c.max(axis=0), atol=1e-4)
    circ = plan["geoFence"]["circles"][0]["circle"]
    ctr = local_first_order(home, *circ["center"], 0)[:2]
    assert np.allclose(m.obstacles[1].min[:2], ctr - circ["radius"], atol=1e-4)
    assert np.allclose(m.obstacles[1].max[:2], ctr + circ["radius"], atol=1e-4)
    for o in m.obstacles:
        assert o.min[2] == m.room.min[2] and o.max[2] == m.room.max[2]

    text = " ".join(res.notes)
    assert "rally" in text and "DO_CHANGE_SPEED" in text and "circular exclusion" in text
    assert "every altitude" in text


def test_import_lossy_cases_are_stated():
    res = qgc.plan_to_mission(load_plan("pentagon_land.plan"), source="p.plan", free_order=True)
    d = res.doc
    text = "\n".join(res.notes)
    assert "5-vertex inclusion fence is not an axis-aligned rectangle" in text
    assert "no takeoff item" in text and d["flight_height"] == pytest.approx(1.0)
    assert "land away from the start" in text and d["return_home"] is False
    assert {j["priority"] for j in d["jobs"]} == {1}  # free order


def test_import_with_ceiling_and_origin():
    plan = load_plan("room_square.plan")
    o = Origin(47.3977, 8.5455, 480.0)
    d = qgc.plan_to_mission(plan, origin=o, ceiling=3.0).doc
    home = plan["mission"]["plannedHomePosition"]
    h = o.to_enu(*home)
    assert np.allclose(d["start"], h, atol=1e-6)
    assert d["room"]["max"][2] == pytest.approx(h[2] + 3.0, abs=1e-6)
    assert d["origin"] == o.as_dict()
    with pytest.raises(InputError, match="--ceiling"):
        qgc.plan_to_mission(plan, ceiling=1.0)


def _mutate(fn):
    plan = load_plan("room_square.plan")
    fn(plan)
    return plan


@pytest.mark.parametrize(
    "change,field",
    [
        (lambda p: p.update(fileType="Mission"), "fileType"),
        (lambda p: p.update(version=3), "version"),
        (lambda p: p["mission"].pop("plannedHomePosition"), "mission.plannedHomePosition"),
        (lambda p: p["mission"]["items"][1].update(frame=10), r"mission.items\[1\].frame"),
        (lambda p: p["mission"]["items"][1].update(frame=1), r"mission.items\[1\].frame"),
        (lambda p: p["mission"]["items"][2]["params"].__setitem__(4, None), r"mission.items\[2\].params\[4:6\]\[0\]"),
        (lambda p: p["mission"]["items"][2]["params"].__setitem__(4, 95.0), r"mission.items\[2\].params\[4:6\]\[0\]"),
        (lambda p: p["mission"]["items"][1]["params"].__setitem__(0, -1), r"mission.items\[1\].params\[0\]"),
        (lambda p: p["mission"]["items"][1].update(type="ComplexItem", complexItemType="survey"), r"mission.items\[1\]: complex item"),
        (lambda p: p["mission"]["items"][1].update(command=31), r"mission.items\[1\].command"),
        (lambda p: p["mission"]["items"][0]["params"].__setitem__(6, 0), r"mission.items\[0\].params\[6\]"),
        (lambda p: p["mission"]["items"][2]["params"].__setitem__(4, 47.3979), r"mission.items\[2\]: waypoint WP3 is outside the inclusion"),
        (lambda p: p["geoFence"]["circles"][0]["circle"].update(center=[47.39775089, 8.5455542]), r"mission.items\[2\]: waypoint WP3 is inside the exclusion geofence geoFence.circles\[0\]"),
        (lambda p: p["geoFence"]["circles"][0]["circle"].update(radius=0), r"geoFence.circles\[0\].circle.radius"),
        (lambda p: p["geoFence"]["polygons"][1].update(polygon=[[1, 2]]), r"geoFence.polygons\[1\].polygon"),
        (lambda p: p["mission"].update(items=[]), "mission.items"),
    ],
)
def test_import_errors_name_the_file_and_field(change, field):
    with pytest.raises(InputError, match=rf"^bad\.plan: {field}"):
        qgc.plan_to_mission(_mutate(change), source="bad.plan")


def _origin_of(path):
    return qgc.load_mission_with_origin(path)


@pytest.mark.parametrize("name", ["two_tables.json", "warehouse.json", "demo.json"])
def test_export_then_import_round_trip_millimetre(tmp_path, name):
    src = MISSIONS / name
    m0 = mission_io.load(src)
    o = Origin(-33.8688, 151.2093, 12.0)
    plan = tmp_path / "x.plan"
    qgc.export_plan(src, plan, origin=o)
    doc = json.loads(plan.read_text())
    assert doc["fileType"] == "Plan" and doc["version"] == 1 and doc["mission"]["version"] == 2
    items = doc["mission"]["items"]
    assert items[0]["command"] == qgc.MAV_CMD_NAV_TAKEOFF
    assert items[-1]["command"] == (qgc.MAV_CMD_NAV_RETURN_TO_LAUNCH if m0.return_home else qgc.MAV_CMD_NAV_LAND)
    # back in the same frame: every position within a millimetre
    res = qgc.import_plan(plan, out=tmp_path / "back.json", origin=o)
    m1, o1 = qgc.load_mission_with_origin(tmp_path / "back.json")
    assert o1 == o
    ordered = sorted(m0.jobs, key=lambda j: j.priority)
    assert len(m1.jobs) == len(ordered)
    for a, b in zip(ordered, m1.jobs):
        assert np.linalg.norm(a.position - b.position) < 1e-3, (a.id, a.position, b.position)
        assert b.dwell == pytest.approx(a.dwell)
    assert np.linalg.norm(m1.start - m0.start) < 1e-3
    assert m1.flight_height == pytest.approx(m0.flight_height, abs=1e-6)
    assert m1.return_home == m0.return_home
    assert np.allclose(m1.room.min[:2], m0.room.min[:2], atol=1e-3)
    assert np.allclose(m1.room.max[:2], m0.room.max[:2], atol=1e-3)
    assert m1.vehicle.max_speed == pytest.approx(m0.vehicle.max_speed)
    # obstacles come back as their footprints, floor to ceiling, unless a job was above one
    exported = [o for o in m0.obstacles if not any(
        o.min[0] <= j.position[0] <= o.max[0] and o.min[1] <= j.position[1] <= o.max[1] for j in m0.jobs)]
    assert len(m1.obstacles) == len(exported)
    for a, b in zip(exported, m1.obstacles):
        assert np.allclose(a.min[:2], b.min[:2], atol=1e-3) and np.allclose(a.max[:2], b.max[:2], atol=1e-3)
        assert b.max[2] == m1.room.max[2]
    # and positions on the globe agree with an independent first-order placement
    home = doc["mission"]["plannedHomePosition"]
    for it, j in zip([i for i in items if i["command"] == 16], ordered):
        p = it["params"]
        local = local_first_order(home, p[4], p[5], p[6]) + o.to_enu(*home)
        assert np.linalg.norm(local - j.position) < 1e-3


def test_export_without_origin_is_an_error_naming_the_field(tmp_path):
    r = gcs("mission", "export", str(MISSIONS / "two_tables.json"), "-o", str(tmp_path / "x.plan"))
    assert r.returncode == 2
    assert "two_tables.json: origin: missing" in r.stderr
    assert not (tmp_path / "x.plan").exists()


def test_export_states_what_a_2d_fence_loses(tmp_path):
    res = qgc.export_plan(MISSIONS / "two_tables.json", tmp_path / "x.plan", origin=Origin(47.0, 8.0, 400.0))
    text = "\n".join(res.notes)
    assert "room height" in text and "2D fence" in text
    assert "obstacle table-1 is not exported: T1-above" in text  # a job above the table
    assert "passes through obstacle" in text


def test_segment_box_test():
    lo, hi = np.zeros(3), np.ones(3)
    assert qgc.segment_hits_box([-1, 0.5, 0.5], [2, 0.5, 0.5], lo, hi)
    assert not qgc.segment_hits_box([-1, 0.5, 1.5], [2, 0.5, 1.5], lo, hi)
    assert not qgc.segment_hits_box([-1, -1, 0.5], [-0.5, 2, 0.5], lo, hi)
    assert qgc.segment_hits_box([0.5, 0.5, 0.5], [0.6, 0.6, 0.6], lo, hi)


def test_cli_import_export_and_origin_field(tmp_path):
    out = tmp_path / "m.json"
    r = gcs("mission", "import", str(DATA / "room_square.plan"), "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["jobs"] == 3 and doc["obstacles"] == 2 and doc["return_home"] is True
    saved = json.loads(out.read_text())
    assert saved["origin"]["lat"] == pytest.approx(47.3977419)
    # export uses the mission's own origin field
    plan = tmp_path / "back.plan"
    r = gcs("mission", "export", str(out), "-o", str(plan), "--json")
    assert r.returncode == 0, r.stderr
    e = json.loads(r.stdout)
    assert e["waypoints"] == 3 and e["fences"] == {"inclusion": 1, "exclusion": 2}
    assert e["planned_home"][:2] == pytest.approx([47.3977419, 8.545594], abs=1e-9)
    # a bad origin field is named
    bad = dict(saved, origin={"lat": 123, "lon": 8})
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    r = gcs("mission", "export", str(tmp_path / "bad.json"), "-o", str(plan))
    assert r.returncode == 2 and "bad.json: origin.lat: latitude 123" in r.stderr
    r = gcs("mission", "import", str(DATA / "room_square.plan"), "-o", str(out), "--origin", "47,x")
    assert r.returncode == 2 and "--origin" in r.stderr


def test_cli_import_bad_json_names_line(tmp_path):
    p = tmp_path / "broken.plan"
    p.write_text('{"fileType": "Plan",\n "version": 1,,}')
    r = gcs("mission", "import", str(p), "-o", str(tmp_path / "m.json"))
    assert r.returncode == 2 and "broken.plan: line 2" in r.stderr
    assert not (tmp_path / "m.json").exists()


def test_export_planned_order(tmp_path):
    r = gcs("mission", "export", str(MISSIONS / "two_tables.json"), "--origin", "47,8,400",
            "--order", "planned", "-o", str(tmp_path / "x.plan"))
    assert r.returncode == 0, r.stderr
    o = gcs("order", str(MISSIONS / "two_tables.json"), "--json")
    order = json.loads(o.stdout)["order"]
    m, _ = qgc.load_mission_with_origin(MISSIONS / "two_tables.json")
    origin = Origin(47, 8, 400)
    items = [i for i in json.loads((tmp_path / "x.plan").read_text())["mission"]["items"] if i["command"] == 16]
    for it, jid in zip(items, order):
        lat, lon, _ = origin.to_geodetic(m.job(jid).position)
        assert it["params"][4] == pytest.approx(float(lat), abs=1e-12)
        assert it["params"][5] == pytest.approx(float(lon), abs=1e-12)
