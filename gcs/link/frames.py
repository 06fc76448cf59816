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


def odometry_to_state(m) -> dict:
    """ODOMETRY (frame LOCAL_NED, twist in LOCAL_NED) -> ENU/FLU state."""
    pos = ned_to_enu([m.x, m.y, m.z])
    vel = ned_to_enu([m.vx, m.vy, m.vz])
    q = quat_ned_frd_to_enu_flu(list(m.q))
    omega = frd_to_flu([m.rollspeed, m.pitchspeed, m.yawspeed])
    cov = list(m.pose_covariance)
    pos_var = [cov[6], cov[0], cov[11]] if not math.isnan(cov[0]) else [math.nan] * 3
    return {"t_us": int(m.time_usec), "pos": pos, "vel": vel, "q": q, "omega": omega,
            "pos_var": pos_var}


def position_target_to_setpoint(m) -> dict:
    return {"t_ms": int(m.time_boot_ms), "pos": ned_to_enu([m.x, m.y, m.z]),
            "vel": ned_to_enu([m.vx, m.vy, m.vz]), "acc": ned_to_enu([m.afx, m.afy, m.afz]),
            "yaw": yaw_ned_to_enu(m.yaw)}
