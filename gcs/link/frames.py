"""The one place on the ground side where the MAVLink wire frames (NED world, FRD
body) become the internal ones (ENU world, FLU body); the inverse of
firmware/sitl/sitl_frames.c.

  world vector NED (n, e, d) -> ENU (e, n, -d)
  body vector  FRD (f, r, d) -> FLU (f, -r, -d)
  attitude     q_ENU<-FLU = q_ENU<-NED (x) q_NED<-FRD (x) q_FRD<-FLU, both fixed
               rotations being pi turns (their own inverses up to sign)
  yaw          psi_ENU = pi/2 - psi_NED
"""

from __future__ import annotations

import math

import numpy as np

from gcs.model.rotation import quat_multiply

_S = math.sqrt(0.5)
_Q_ENU_NED = np.array([0.0, _S, _S, 0.0])
_Q_FRD_FLU = np.array([0.0, 1.0, 0.0, 0.0])


def ned_to_enu(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


enu_to_ned = ned_to_enu  # the swap is its own inverse


def frd_to_flu(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return np.stack([v[..., 0], -v[..., 1], -v[..., 2]], axis=-1)


def quat_ned_frd_to_enu_flu(q) -> np.ndarray:
    out = quat_multiply(quat_multiply(_Q_ENU_NED, np.asarray(q, dtype=float)), _Q_FRD_FLU)
    return out if out[0] >= 0 else -out


def yaw_ned_to_enu(yaw: float) -> float:
    y = math.pi / 2 - yaw
    return math.atan2(math.sin(y), math.cos(y))


# One frame's fields (the ground turns every received frame it keeps): the same maps on
# plain floats, without numpy's per-call cost for 3 and 4 numbers (ned_to_enu on a
# list took ~30 us, quat_ned_frd_to_enu_flu ~40 us; these take 1-3 us).

def _enu(n: float, e: float, d: float) -> np.ndarray:
    return np.array((e, n, -d))


def _qmul(p, q) -> tuple:
    """Hamilton product p (x) q of [w, x, y, z] tuples, (2.25)-(2.31)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz, pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx, pw * qz + px * qy - py * qx + pz * qw)


_Q_ENU_NED_T = tuple(float(v) for v in _Q_ENU_NED)
_Q_FRD_FLU_T = tuple(float(v) for v in _Q_FRD_FLU)


def _quat_enu_flu(q) -> np.ndarray:
    """quat_ned_frd_to_enu_flu of one quaternion."""
    out = _qmul(_qmul(_Q_ENU_NED_T, tuple(float(v) for v in q)), _Q_FRD_FLU_T)
    return np.array(out) if out[0] >= 0 else -np.array(out)


def odometry_to_state(m) -> dict:
    """ODOMETRY (frame LOCAL_NED, twist in LOCAL_NED) -> ENU/FLU state."""
    cov = m.pose_covariance
    pos_var = [cov[6], cov[0], cov[11]] if not math.isnan(cov[0]) else [math.nan] * 3
    return {"t_us": int(m.time_usec), "pos": _enu(m.x, m.y, m.z), "vel": _enu(m.vx, m.vy, m.vz),
            "q": _quat_enu_flu(m.q), "omega": np.array((float(m.rollspeed), -m.pitchspeed, -m.yawspeed)),
            "pos_var": pos_var}


def position_target_to_setpoint(m) -> dict:
    return {"t_ms": int(m.time_boot_ms), "pos": _enu(m.x, m.y, m.z),
            "vel": _enu(m.vx, m.vy, m.vz), "acc": _enu(m.afx, m.afy, m.afz),
            "yaw": yaw_ned_to_enu(m.yaw)}
