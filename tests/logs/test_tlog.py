"""tlog writing and reading (gcs.logs.tlog): every frame of a log decodes with pymavlink
and the project's dialect (firmware/mavlink/gcs.xml), and pymavlink's own tlog reader
(mavutil) agrees with ours on every frame and timestamp."""

import json
import math
import os
import subprocess
import sys
from datetime import datetime, timezone

import pytest

from gcs.errors import InputError
from gcs.logs import tlog

T0 = 1_765_000_000_000_000  # microseconds since the epoch (late 2025)


@pytest.fixture(scope="module")
def dialect():
    mod = tlog.load_dialect()
    assert hasattr(mod, "MAVLink_trajectory_piece_message"), "not the project's dialect"
    return mod


def _frames(dialect):
    """A mixed flight's worth of frames: vehicle 1 (autopilot, simulator), vehicle 2,
    the ground (255/190), a gcs dialect message and a signed frame."""
    v1 = dialect.MAVLink(None, srcSystem=1, srcComponent=1)
    sim = dialect.MAVLink(None, srcSystem=1, srcComponent=25)
    v2 = dialect.MAVLink(None, srcSystem=2, srcComponent=1)
    gnd = dialect.MAVLink(None, srcSystem=255, srcComponent=190)
    nan = float("nan")
    out = []
    for k in range(20):
        t = k * 20_000
        out.append((v1, v1.heartbeat_encode(2, 0, 1, k, 4)))
        out.append((v1, v1.odometry_encode(t, 1, 8, 0.1 * k, -0.2, -1.0, [1, 0, 0, 0], 0.5, 0, 0, 0, 0, 0.1,
                                           [0.01] + [nan] * 20, [nan] * 21, 0, 2, 100)))
        out.append((sim, sim.odometry_encode(t, 1, 8, 0.1 * k + 0.01, -0.2, -1.0, [1, 0, 0, 0], 0.5, 0, 0, 0, 0, 0.1,
                                             [nan] * 21, [nan] * 21, 0, 0, 100)))
        out.append((v1, v1.position_target_local_ned_encode(t // 1000, 1, 0, 0.1 * k, -0.2, -1.0, 0.5, 0, 0, 0, 0, 0, 0.3, 0)))
        out.append((v2, v2.heartbeat_encode(2, 0, 1, k, 3)))
    out.append((gnd, gnd.command_long_encode(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)))  # arm
    out.append((v1, v1.command_ack_encode(400, 0)))
    out.append((gnd, gnd.trajectory_piece_encode(1, 1, 7, 0, 1, 0, 0.5, [float(i) for i in range(32)])))
    signer = dialect.MAVLink(None, srcSystem=255, srcComponent=190)
    signer.signing.secret_key = bytes(range(32))
    signer.signing.link_id = 1
    signer.signing.timestamp = 1
    signer.signing.sign_outgoing = True
    out.append((signer, signer.command_long_encode(2, 1, 400, 0, 0, 0, 0, 0, 0, 0, 0)))
    return [(enc, msg) for enc, msg in out]


def write_log(path, dialect):
    frames, sent = [], []
    with tlog.TlogWriter(path) as w:
        for i, (enc, msg) in enumerate(_frames(dialect)):
            buf = msg.pack(enc)
            w.write(buf, T0 + 1000 * i)
            frames.append(buf)
            sent.append(msg)
    return frames, sent


def test_every_frame_decodes_with_the_project_dialect(tmp_path, dialect):
    p = tmp_path / "f.tlog"
    frames, sent = write_log(p, dialect)
    st = tlog.Stats()
    got = list(tlog.decode(p, module=dialect, stats=st))
    assert st.records == len(frames) and st.decoded == len(frames) and st.bad_crc == 0 and st.unknown == 0
    assert st.truncated_at is None
    for i, ((rec, msg), buf, want) in enumerate(zip(got, frames, sent)):
        assert rec.t_us == T0 + 1000 * i
        assert rec.frame == buf
        assert msg.get_type() == want.get_type()
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (want.get_srcSystem(), want.get_srcComponent())
        for f in want.get_fieldnames():
            a, b = getattr(want, f), getattr(msg, f)
            if isinstance(a, float) and math.isnan(a):
                assert math.isnan(b)
            elif isinstance(a, list):
                assert all((math.isnan(x) and math.isnan(y)) or abs(x - y) <= 1e-6 * max(1, abs(x))
                           for x, y in zip(a, b)), f
            elif isinstance(a, float):
                assert b == pytest.approx(a, rel=1e-6), f
            else:
                assert a == b, f
    assert st.by_type["TRAJECTORY_PIECE"] == 1 and st.by_type["ODOMETRY"] == 40
    assert got[-1][0].frame[2] & 1  # the signed frame kept its signature


def test_pymavlink_own_tlog_reader_agrees(tmp_path, dialect, monkeypatch):
    """mavutil's tlog reader (as MAVExplorer uses it), with the project dialect."""
    from pymavlink import mavutil
    import pymavlink.dialects.v20 as v20

    p = tmp_path / "f.tlog"
    frames, sent = write_log(p, dialect)
    old = mavutil.current_dialect
    monkeypatch.setenv("MAVLINK20", "1")
    monkeypatch.setitem(sys.modules, "pymavlink.dialects.v20.gcs_project", dialect)
    monkeypatch.setattr(v20, "gcs_project", dialect, raising=False)
    try:
        mlog = mavutil.mavlink_connection(str(p), dialect="gcs_project")
        msgs = []
        while True:
            m = mlog.recv_msg()
            if m is None:
                break
            msgs.append(m)
        mlog.close()
    finally:
        mavutil.set_dialect(old)
    assert [m.get_type() for m in msgs] == [m.get_type() for m in sent]
    # mavutil keeps the low two bits of the stamp as a link number; compare to 1 us
    assert all(abs(m._timestamp - (T0 + 1000 * i) * 1e-6) < 5e-6 for i, m in enumerate(msgs))


def test_truncated_tail_is_reported_not_raised(tmp_path, dialect):
    p = tmp_path / "cut.tlog"
    frames, _ = write_log(p, dialect)
    data = p.read_bytes()
    p.write_bytes(data[:-5])
    st = tlog.Stats()
    recs = list(tlog.iter_records(p, st))
    assert len(recs) == len(frames) - 1
    assert st.truncated_at == len(data) - 8 - len(frames[-1])


def test_garbage_is_an_error_naming_file_and_byte(tmp_path, dialect):
    p = tmp_path / "bad.tlog"
    frames, _ = write_log(p, dialect)
    data = bytearray(p.read_bytes())
    off = 8 + len(frames[0]) + 8
    data[off] = 0x42
    p.write_bytes(bytes(data))
    with pytest.raises(InputError, match=rf"bad.tlog: byte {off}: 0x42 is not a MAVLink start byte \(record 2"):
        list(tlog.iter_records(p, tlog.Stats()))
    (tmp_path / "empty.tlog").write_bytes(b"")
    with pytest.raises(InputError, match="empty.tlog: empty"):
        list(tlog.iter_records(tmp_path / "empty.tlog"))


def test_bad_crc_is_counted(tmp_path, dialect):
    p = tmp_path / "crc.tlog"
    frames, _ = write_log(p, dialect)
    data = bytearray(p.read_bytes())
    data[8 + 12] ^= 0xFF  # a payload byte of the first frame
    p.write_bytes(bytes(data))
    st = tlog.Stats()
    got = list(tlog.decode(p, module=dialect, stats=st))
    assert got[0][1] is None and st.bad_crc == 1 and st.decoded == len(frames) - 1


def test_v1_frames_are_framed_too(tmp_path):
    from pymavlink.dialects.v10 import common as v1

    mav = v1.MAVLink(None, srcSystem=3, srcComponent=1)
    buf = mav.heartbeat_encode(2, 0, 0, 0, 4).pack(mav)
    p = tmp_path / "v1.tlog"
    with tlog.TlogWriter(p) as w:
        w.write(buf, T0)
        w.write(buf, T0 + 1)
    recs = list(tlog.iter_records(p))
    assert [r.frame for r in recs] == [buf, buf] and recs[0].frame[0] == 0xFE


def test_logs_are_never_overwritten(tmp_path):
    p = tmp_path / "a.tlog"
    with tlog.TlogWriter(p) as w:
        w.write(b"\xfd\x00\x00\x00\x00\x01\x01\x00\x00\x00\x00\x00", T0)
    with pytest.raises(FileExistsError):
        tlog.TlogWriter(p)
    now = datetime(2026, 12, 13, 11, 34, 44, tzinfo=timezone.utc)
    paths = {tlog.new_log_path(tmp_path / "logs", now=now) for _ in range(3)}
    assert sorted(x.name for x in paths) == [
        "flight-20261213T113444Z-2.tlog", "flight-20261213T113444Z-3.tlog", "flight-20261213T113444Z.tlog"]
    w = tlog.open_new_log(tmp_path / "logs")
    w.write(b"x", T0)
    w.close()
    assert w.path.read_bytes()[:8] == T0.to_bytes(8, "big") and len(list((tmp_path / "logs").iterdir())) == 4


def test_cli_log_info(tmp_path, dialect):
    p = tmp_path / "f.tlog"
    frames, _ = write_log(p, dialect)
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "log", "info", str(p), "--json"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["records"] == len(frames) and doc["decoded"] == len(frames)
    assert doc["messages"]["HEARTBEAT"] == 40
    assert doc["duration_s"] == pytest.approx((len(frames) - 1) * 1e-3)
