"""Wall-clock flights under load: synchronised start skew, telemetry rate, and whether
the link-loss failsafe stays quiet while busy processes hog the cores.

For each number of busy processes (`--busy 0,2,4`: each a Python loop spinning at
normal priority), three wall-clock SITL vehicles fly a 1.5 s hover line (gcs.flight):
TIMESYNC offsets, "start at T", land. Reported per load: the start skew on the
machine's CLOCK_MONOTONIC (each SITL prints its boot instant and reports the start
it accepted), the slowest vehicle's telemetry rate as the ground received it, the
failsafe stages seen on the vehicles' consoles (link_lost > 0: the ground's 10 Hz
heartbeats missed the 3 s timeout), and the worst landing distance from home.
These are wall-clock figures: a benchmark, not a test. Parameter set: crazyflie2.

The JSON: {"vehicles", "target_skew_ms", "target_telemetry_hz", "rows": [{
  "busy_processes", "start_skew_ms",
  "min_telemetry_hz":  the slowest vehicle's rate of its estimate stream, ODOMETRY
                       from component 1 (the SITL sends it at 50 Hz, --telemetry-hz),
                       counted in the flight log by the ground's receive stamps over
                       the span from that vehicle's first to last one; every other
                       frame (truth ODOMETRY of component 25, setpoints, heartbeats,
                       ACKs) left out,
  "failsafe_events", "all_landed", "max_home_error_m"}]}"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile

NAME = "sync"
HELP = "wall-clock sync start skew, telemetry rate and failsafe under CPU load (3 vehicles)"


def add_arguments(p) -> None:
    p.add_argument("--busy", default="0,2,4", help="numbers of busy processes to run beside (default 0,2,4)")
    p.add_argument("--vehicles", type=int, default=3)


def _hover_line(duration: float = 1.5):
    import numpy as np

    from gcs.trajectory import Trajectory

    c = np.zeros((1, 4, 8))
    c[0, 2, 0] = 0.5
    return Trajectory([duration], c)


@contextlib.contextmanager
def busy_processes(n: int):
    """n processes spinning at normal priority while the block runs."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
    try:
        yield hogs
    finally:
        for h in hogs:
            h.kill()
            h.wait()


def estimate_rates_hz(log_path, ids) -> dict:
    """Per vehicle id: the rate (Hz) of its estimate ODOMETRY (component 1) in a
    wall-clock flight log, from the receive stamps of its first and last one."""
    from gcs.link import dialect
    from gcs.logs.tlog import decode

    stamps: dict = {vid: [] for vid in ids}
    for rec, m in decode(log_path):
        if (m is not None and m.get_type() == "ODOMETRY" and m.get_srcSystem() in stamps
                and m.get_srcComponent() == dialect.AUTOPILOT_COMPID):
            stamps[m.get_srcSystem()].append(rec.t_us)
    return {vid: (len(t) - 1) / ((t[-1] - t[0]) * 1e-6) if len(t) > 1 and t[-1] > t[0] else 0.0
            for vid, t in stamps.items()}


def _one(busy: int, vehicles: int) -> dict:
    from gcs.flight import fly

    fd, log = tempfile.mkstemp(suffix=".tlog")  # an empty file: fly takes it
    os.close(fd)
    try:
        with busy_processes(busy):
            r = fly(_hover_line(), vehicles=vehicles, lockstep=False, seed=4, log=log)
        rates = estimate_rates_hz(log, range(1, vehicles + 1))
    finally:
        os.unlink(log)
    vs = r["vehicles"].values()
    return {"busy_processes": busy, "start_skew_ms": r["start_skew_ms"],
            "min_telemetry_hz": min(rates.values()),
            "failsafe_events": sum(v["failsafe_events"] for v in vs),
            "all_landed": all(v["final_mode"] == "idle" for v in vs),
            "max_home_error_m": max(v["home_error_m"] for v in vs)}


def run(args) -> dict:
    loads = [int(x) for x in str(getattr(args, "busy", "0,2,4")).split(",") if x.strip()]
    rows = [_one(b, getattr(args, "vehicles", 3)) for b in loads]
    return {"vehicles": getattr(args, "vehicles", 3), "rows": rows,
            "target_skew_ms": 1.0, "target_telemetry_hz": 50.0}
