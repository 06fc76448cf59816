"""The generated gcs dialect: the reduced Python module encodes the standard messages
byte for byte as pymavlink's full common.xml module does (same ids, CRC extras), the
gcs messages fit 255 bytes, and the ground-side frame conversions invert the vehicle's."""

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common

from gcs.link import dialect, frames
from gcs.model.rotation import euler_to_quat, quat_to_matrix


def test_standard_messages_identical_to_common():
    d = dialect.load()
    a = dialect.new_mavlink(3, 1)
    b = common.MAVLink(None, srcSystem=3, srcComponent=1)
    msgs = [
        ("heartbeat_encode", (2, 0, 1, 5, 4)),
        ("timesync_encode", (123456789, 987654321)),
        ("command_long_encode", (1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)),
        ("position_target_local_ned_encode", (10, 1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 0.1, 0.2)),
        ("odometry_encode", (1, 1, 0, 1, 2, 3, [1, 0, 0, 0], 4, 5, 6, 7, 8, 9, [0.0] * 21, [0.0] * 21, 0, 8, 0)),
    ]
    for name, args in msgs:
        fa = getattr(a, name)(*args).pack(a)
        fb = getattr(b, name)(*args).pack(b)
        assert fa == fb, name
    assert d.MAVLINK_MSG_ID_ODOMETRY == common.MAVLINK_MSG_ID_ODOMETRY


def test_gcs_messages_round_trip_and_fit():
    d = dialect.load()
    mav = dialect.new_mavlink()
    m = mav.trajectory_piece_encode(1, 1, 77, 5, 60, 0, 1.25, [float(i) for i in range(32)])
    buf = m.pack(mav)
    assert len(buf) - 12 <= 255
    back = dialect.new_mavlink().decode(bytearray(buf))
    assert back.get_type() == "TRAJECTORY_PIECE"
    assert list(back.coeffs) == [float(i) for i in range(32)]
    assert back.upload_id == 77 and back.seq == 5 and back.count == 60
    for msg_id, cls in d.mavlink_map.items():
        assert cls.unpacker.size <= 255
    assert d.MAV_CMD_GCS_TRAJECTORY_START == 42700


def test_frames_ned_enu_and_attitude():
    rng = np.random.default_rng(0)
    for _ in range(50):
        eta = rng.uniform(-1, 1, 3)
        q_enu = euler_to_quat(eta)
        # the vehicle-side conversion, written out: q_NED<-FRD = q_NED<-ENU q q_FLU<-FRD
        s = math.sqrt(0.5)
        from gcs.model.rotation import quat_multiply
        q_ned = quat_multiply(quat_multiply(np.array([0, s, s, 0]), q_enu), np.array([0, 1, 0, 0]))
        back = frames.quat_ned_frd_to_enu_flu(q_ned)
        if np.dot(back, q_enu) < 0:
            back = -back
        assert np.allclose(back, q_enu, atol=1e-12)
        # a body vector: R_ENU v_FLU == conv(R_NED v_FRD)
        v = rng.normal(size=3)
        lhs = quat_to_matrix(q_enu) @ v
        rhs = frames.ned_to_enu(quat_to_matrix(q_ned) @ np.array([v[0], -v[1], -v[2]]))
        assert np.allclose(lhs, rhs, atol=1e-12)
    assert frames.yaw_ned_to_enu(math.pi / 2) == pytest.approx(0.0)
