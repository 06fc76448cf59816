"""`gcs log export FILE.tlog -o FILE.mcap` (gcs.logs.mcap_export): an MCAP file with
Foxglove's JSON schemas, read back with the mcap package's own reader. The expected
ENU/FLU poses are built here from rotation matrices (scipy), independently of the
quaternion products the exporter uses."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gcs.logs import tlog
from gcs.logs.mcap_export import export

mcap_reader = pytest.importorskip("mcap.reader")

T0 = 1_765_000_000_000_000
P = np.array([[0, 1, 0], [1, 0, 0], [0, 0, -1]], float)  # ENU <-> NED
F = np.diag([1.0, -1.0, -1.0])  # FLU <-> FRD


def truth(t):
    """An ENU/FLU state: a climbing turn with roll and pitch."""
    p = np.array([math.cos(t), 2 * math.sin(t), 1 + 0.1 * t])
    v = np.array([-math.sin(t), 2 * math.cos(t), 0.1])
    R = Rotation.from_euler("ZYX", [0.3 + t, 0.1 * math.sin(t), 0.2], degrees=False)
    return p, v, R


def to_wire(p, v, R):
    """ENU/FLU -> the NED/FRD of ODOMETRY, by matrices."""
    Rn = P @ R.as_matrix() @ F
    x, y, z, w = Rotation.from_matrix(Rn).as_quat()
    return P @ p, P @ v, [w, x, y, z]


@pytest.fixture(scope="module")
def dialect():
    return tlog.load_dialect()


def make_log(path, dialect, n=50):
    est = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
    sim = dialect.MAVLink(None, srcSystem=1, srcComponent=25)
    gnd = dialect.MAVLink(None, srcSystem=255, srcComponent=190)
    nan = float("nan")
    with tlog.TlogWriter(path) as w:
        w.write(gnd.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(gnd), T0)
        for k in range(n):
            t = 0.02 * k
            tu = T0 + 20_000 * k + 1
            p, v, R = truth(t)
            pn, vn, q = to_wire(p, v, R)
            cov = [0.04, 0, 0, 0, 0, 0, 0.09, 0, 0, 0, 0, 0.01] + [nan] * 9  # var n, e, d
            w.write(sim.odometry_encode(int(t * 1e6), 1, 8, *pn, q, *vn, 0.1, 0.2, 0.3, [nan] * 21, [nan] * 21, 0, 0, 100).pack(sim), tu)
            pe = p + [0.01, -0.02, 0.03]
            pen = P @ pe
            w.write(est.odometry_encode(int(t * 1e6), 1, 8, *pen, q, *vn, 0.1, 0.2, 0.3, cov, [nan] * 21, 0, 2, 100).pack(est), tu + 1)
            sp = p + [0.1, 0, 0]
            spn = P @ sp
            yaw_ned = math.pi / 2 - 0.3
            w.write(est.position_target_local_ned_encode(int(t * 1e3), 1, 0, *spn, 0, 0, 0, 0, 0, 0, yaw_ned, 0).pack(est), tu + 2)
        w.write(est.heartbeat_encode(2, 0, 1, 0, 4).pack(est), T0 + 20_000 * n)


def read_mcap(path):
    with open(path, "rb") as f:
        r = mcap_reader.make_reader(f)
        summary = r.get_summary()
        msgs = [(s, c, m, json.loads(m.data)) for s, c, m in r.iter_messages()]
    return summary, msgs


def conforms(doc, schema, path="$"):
    t = schema.get("type")
    if t == "object":
        assert isinstance(doc, dict), path
        for k, sub in schema.get("properties", {}).items():
            if k in doc:
                conforms(doc[k], sub, f"{path}.{k}")
        return
    if t == "number":
        assert doc is None or (isinstance(doc, (int, float)) and not isinstance(doc, bool)), path
    elif t == "integer":
        assert isinstance(doc, int) and doc >= schema.get("minimum", -math.inf), path
    elif t == "string":
        assert isinstance(doc, str), path
    elif t == "array":
        assert isinstance(doc, list), path


def test_mcap_poses_transforms_and_series(tmp_path, dialect):
    log = tmp_path / "f.tlog"
    make_log(log, dialect)
    out = tmp_path / "f.mcap"
    doc = export(log, out, module=dialect, progress=False)
    assert doc["records"] == 2 + 3 * 50 and doc["decoded"] == doc["records"]
    summary, msgs = read_mcap(out)

    schemas = {s.name: s for s in summary.schemas.values()}
    for name in ("foxglove.PoseInFrame", "foxglove.FrameTransform"):
        assert schemas[name].encoding == "jsonschema"
        assert json.loads(schemas[name].data)["title"] == name
    assert all(c.message_encoding == "json" for c in summary.channels.values())
    topics = {c.topic for c in summary.channels.values()}
    assert {"/vehicle1/estimate", "/vehicle1/truth", "/vehicle1/setpoint", "/tf", "/vehicle1/error",
            "/vehicle1/estimate/state", "/vehicle1/truth/state", "/vehicle1/setpoint/state",
            "/mavlink/255/190/COMMAND_LONG", "/mavlink/1/25/ODOMETRY", "/mavlink/1/1/HEARTBEAT"} <= topics
    assert summary.statistics.message_count == len(msgs)

    for s, c, m, d in msgs:
        conforms(d, json.loads(s.data))
        assert m.log_time >= T0 * 1000

    truth_poses = [(m.log_time, d) for s, c, m, d in msgs if c.topic == "/vehicle1/truth"]
    assert len(truth_poses) == 50
    for k, (t_ns, d) in enumerate(truth_poses):
        assert t_ns == (T0 + 20_000 * k + 1) * 1000
        assert d["timestamp"] == {"sec": t_ns // 10**9, "nsec": t_ns % 10**9}
        p, v, R = truth(0.02 * k)
        pos = d["pose"]["position"]
        assert np.allclose([pos["x"], pos["y"], pos["z"]], p, atol=1e-5)
        o = d["pose"]["orientation"]
        q = np.array([o["x"], o["y"], o["z"], o["w"]])
        want = R.as_quat()
        assert min(np.linalg.norm(q - want), np.linalg.norm(q + want)) < 1e-5  # float32 on the wire
        assert d["frame_id"] == "world"

    tfs = [d for s, c, m, d in msgs if c.topic == "/tf"]
    assert {d["child_frame_id"] for d in tfs} == {"vehicle1", "vehicle1/truth"}
    assert all(d["parent_frame_id"] == "world" for d in tfs)

    st = [d for s, c, m, d in msgs if c.topic == "/vehicle1/estimate/state"]
    assert st[0]["position_std"] == pytest.approx({"x": 0.3, "y": 0.2, "z": 0.1}, abs=1e-6)  # east from var e
    assert st[0]["body_rate"] == pytest.approx({"x": 0.1, "y": -0.2, "z": -0.3}, abs=1e-6)  # FRD -> FLU
    sp = [d for s, c, m, d in msgs if c.topic == "/vehicle1/setpoint/state"]
    assert sp[0]["yaw"] == pytest.approx(0.3, abs=1e-6)
    err = [d for s, c, m, d in msgs if c.topic == "/vehicle1/error"]
    # truth comes first at each step, so it is compared with the previous estimate/setpoint
    assert err[-1]["estimate_m"] == pytest.approx(np.linalg.norm(truth(0.96)[0] + [0.01, -0.02, 0.03] - truth(0.98)[0]), abs=1e-5)
    cmd = [d for s, c, m, d in msgs if c.topic == "/mavlink/255/190/COMMAND_LONG"]
    assert cmd[0]["command"] == 400 and cmd[0]["param1"] == 1.0
    odo = [d for s, c, m, d in msgs if c.topic == "/mavlink/1/1/ODOMETRY"]
    assert odo[0]["pose_covariance"][12] is None  # NaN -> null (JSON has no NaN)


def test_cli_export_and_errors(tmp_path, dialect):
    log = tmp_path / "f.tlog"
    make_log(log, dialect, n=5)
    out = tmp_path / "f.mcap"
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "log", "export", str(log), "-o", str(out), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["topics"]["/vehicle1/truth"] == 5 and out.read_bytes()[:8] == b"\x89MCAP0\r\n"
    bad = tmp_path / "bad.tlog"
    bad.write_bytes(b"\x00" * 8 + b"\x33" * 20)
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "log", "export", str(bad), "-o", str(tmp_path / "b.mcap")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "bad.tlog: byte 8" in r.stderr
    assert not (tmp_path / "b.mcap").exists()  # atomic: nothing half-written
