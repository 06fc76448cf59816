"""A flight log (.tlog) as time series per vehicle, for the Replay tab: estimate and
truth poses (ODOMETRY from components 1 and 25), setpoints
(POSITION_TARGET_LOCAL_NED) and the commander state (HEARTBEAT), on the log's own
time axis (seconds since its first record)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from gcs.errors import InputError


@dataclass
class Series:
    t: list = field(default_factory=list)
    pos: list = field(default_factory=list)
    q: list = field(default_factory=list)
    var: list = field(default_factory=list)

    def arrays(self):
        return (np.asarray(self.t, float), np.asarray(self.pos, float).reshape(-1, 3),
                np.asarray(self.q, float).reshape(-1, 4), np.asarray(self.var, float).reshape(-1, 3))


@dataclass
class VehicleLog:
    estimate: Series = field(default_factory=Series)
    truth: Series = field(default_factory=Series)
    setpoint: Series = field(default_factory=Series)
    modes: list = field(default_factory=list)  # (t, mode)

    def finish(self) -> None:
        self.est = self.estimate.arrays()
        self.tru = self.truth.arrays()
        self.sp = self.setpoint.arrays()

    def mode_at(self, t: float) -> str:
        mode = "unknown"
        for tm, m in self.modes:
            if tm > t:
                break
            mode = m
        return mode


def sample(series, t: float):
    """The last sample of (t, pos, q, var) at or before t, or None."""
    ts = series[0]
    if ts.size == 0 or t < ts[0]:
        return None
    i = int(np.searchsorted(ts, t, side="right") - 1)
    return series[1][i], (series[2][i] if series[2].size else None), (series[3][i] if series[3].size else None)


def load_replay(path) -> tuple[dict[int, VehicleLog], float]:
    """Vehicle id -> VehicleLog, and the log's duration [s]."""
    from gcs.link import dialect, frames
    from gcs.logs.tlog import decode

    vehicles: dict[int, VehicleLog] = {}
    t0 = None
    t_last = 0.0
    try:
        records = list(decode(path))
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    for rec, m in records:
        if m is None:
            continue
        if t0 is None:
            t0 = rec.t_us
        t = (rec.t_us - t0) / 1e6
        t_last = max(t_last, t)
        kind, sysid, comp = m.get_type(), m.get_srcSystem(), m.get_srcComponent()
        if sysid == dialect.GROUND_SYSID:
            continue
        v = vehicles.setdefault(sysid, VehicleLog())
        if kind == "ODOMETRY":
            st = frames.odometry_to_state(m)
            s = v.truth if comp == dialect.TRUTH_COMPID else v.estimate
            s.t.append(t)
            s.pos.append(st["pos"])
            s.q.append(st["q"])
            s.var.append(st["pos_var"])
        elif kind == "POSITION_TARGET_LOCAL_NED":
            sp = frames.position_target_to_setpoint(m)
            v.setpoint.t.append(t)
            v.setpoint.pos.append(sp["pos"])
        elif kind == "HEARTBEAT" and comp == dialect.AUTOPILOT_COMPID:
            mode = dialect.decode_custom_mode(m.custom_mode)["mode"]
            # idle after a flight is "landed", as the live Fleet tab says
            flown = any(m_ in ("takeoff", "hover", "follow", "landing") for _, m_ in v.modes[-1:]) or \
                (v.modes and v.modes[-1][1] == "landed")
            v.modes.append((t, "landed" if mode == "idle" and flown else mode))
    vehicles = {k: v for k, v in vehicles.items() if v.estimate.t or v.truth.t}
    if not vehicles:
        raise InputError(f"{path}: no vehicle poses (ODOMETRY) in this log")
    for v in vehicles.values():
        v.finish()
    return dict(sorted(vehicles.items())), t_last


def tracking_error(v: VehicleLog) -> tuple[np.ndarray, np.ndarray]:
    """(t, |estimate - setpoint|) at the estimate's samples (setpoint held)."""
    t, pos = v.est[0], v.est[1]
    if t.size == 0 or v.sp[0].size == 0:
        return t, np.full(t.shape, np.nan)
    idx = np.searchsorted(v.sp[0], t, side="right") - 1
    err = np.linalg.norm(pos - v.sp[1][np.clip(idx, 0, None)], axis=1)
    return t, np.where(idx >= 0, err, np.nan)
