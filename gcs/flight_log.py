"""A flight's log: opened (never overwriting one), released at the end of the flight
whatever happened, digested, and read back for the figures of gcs.flight (tracking and
estimate RMSE from ODOMETRY, components 1 and 25, and POSITION_TARGET_LOCAL_NED)."""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from gcs.errors import InputError


def open_log(log):
    """(TlogWriter, temporary path to remove or None). An empty file (reserved by
    new_log_path or mkstemp) is taken; any other is kept."""
    from gcs.logs.tlog import TlogWriter

    tmp = None
    if log is None:
        fd, tmp = tempfile.mkstemp(suffix=".tlog")
        os.close(fd)
        log = tmp
    try:
        return TlogWriter(log, _reserved=os.path.exists(log) and os.path.getsize(log) == 0), tmp
    except FileExistsError:
        raise InputError(f"--log: {log} exists; a flight log is never overwritten") from None


def release(fleet, tlog, tmp, *ends) -> None:
    """The end of a flight, whatever happened: the fleet closed, then each of `ends`
    that is not None called (each a callable of no arguments that ends one thing the
    flight started: `sim.stop`, `bridge.stop`, `session.close`), the log closed and a
    temporary log removed."""
    if fleet is not None:
        fleet.close()
    for end in ends:
        if end is not None:
            end()
    tlog.close()
    if tmp:
        try:
            os.unlink(tmp)
        except OSError:
            pass


def log_digest(path) -> str:
    """SHA-256 of a flight log's bytes (time stamps and frames)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _rmse(d: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def series(path, ids) -> tuple[dict, dict, dict]:
    """Per vehicle: {ms: position} of the truth, the estimate and the setpoint."""
    from gcs.link import dialect, frames
    from gcs.logs.tlog import decode

    truth, est, sp = {}, {}, {}
    for _, m in decode(path):
        if m is None or m.get_srcSystem() not in ids:
            continue
        t, sysid = m.get_type(), m.get_srcSystem()
        if t == "ODOMETRY":
            pos = frames.ned_to_enu([m.x, m.y, m.z])
            into = truth if m.get_srcComponent() == dialect.TRUTH_COMPID else est
            into.setdefault(sysid, {})[int(m.time_usec) // 1000] = pos
        elif t == "POSITION_TARGET_LOCAL_NED":
            sp.setdefault(sysid, {})[int(m.time_boot_ms)] = frames.ned_to_enu([m.x, m.y, m.z])
    return truth, est, sp


def analyse_tlog(path, windows: dict) -> dict:
    """Per vehicle id: tracking and estimate RMSE over windows[id] = (t0_us, t1_us) of
    the vehicle clock, or a list of them (a flight in parts), from the tlog's ODOMETRY
    (components 1 and 25) and POSITION_TARGET_LOCAL_NED."""
    truth, est, sp = series(path, set(windows))
    out = {}
    for vid, spans in windows.items():
        spans = [spans] if isinstance(spans, tuple) else spans
        tr, es, se = truth.get(vid, {}), est.get(vid, {}), sp.get(vid, {})
        keys = [k for k in tr if any(t0 // 1000 <= k <= t1 // 1000 for t0, t1 in spans)]
        k_sp = [k for k in keys if k in se]
        k_es = [k for k in keys if k in es]
        track = _rmse(np.array([tr[k] - se[k] for k in k_sp])) if k_sp else math.nan
        estim = _rmse(np.array([es[k] - tr[k] for k in k_es])) if k_es else math.nan
        out[vid] = {"final_position": tr[max(tr)] if tr else None, "tracking_rmse_m": track,
                    "estimate_rmse_m": estim, "samples": len(k_sp), "estimate_samples": len(k_es)}
    return out
