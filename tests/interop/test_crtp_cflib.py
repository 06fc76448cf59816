"""Unmodified cflib flies the SITL over CRTP (issue 13): `udp://127.0.0.1:PORT`, one
CRTP packet per datagram, as Bitcraze's own simulator link. The SITL is a real process
in wall-clock mode; every wait is on a condition the vehicle reports (its mode in the
log block), never a sleep that decides an outcome.

Printed, not asserted (timings are benchmarks): the connect time through udp:// and
the upload time of a 31-piece trajectory."""

from __future__ import annotations

import queue
import socket
import threading
import time
from pathlib import Path

import numpy as np
import pytest

cflib = pytest.importorskip("cflib")
import cflib.crtp  # noqa: E402
from cflib.crazyflie import Crazyflie  # noqa: E402
from cflib.crazyflie.log import LogConfig  # noqa: E402
from cflib.crazyflie.mem import MemoryElement, Poly4D  # noqa: E402
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie  # noqa: E402
from cflib.crazyflie.syncLogger import SyncLogger  # noqa: E402

from gcs.sitl import SitlProcess  # noqa: E402
from gcs.trajectory import Trajectory, read_csv  # noqa: E402

FIG8 = Path(__file__).resolve().parents[2] / "missions" / "figure8.csv"
MODE = {"idle": 0, "armed": 1, "takeoff": 2, "hover": 3, "follow": 4, "landing": 5, "emergency": 6}
TIMEOUT = 60.0  # s of wall clock for any one wait (a busy machine is slow, not wrong)


@pytest.fixture
def vehicle():
    """One SITL with CRTP on a free port; its MAVLink goes to a socket nobody reads."""
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    sitl = SitlProcess(1, sink.getsockname()[1], crtp_port=0)
    cflib.crtp.init_drivers()
    try:
        yield sitl
    finally:
        sitl.stop()
        sink.close()


def pieces_of(traj: Trajectory) -> list[Poly4D]:
    out = []
    for d, c in zip(traj.durations, traj.coeffs):
        polys = [Poly4D.Poly([float(v) for v in c[a]] + [0.0] * (7 - traj.degree)) for a in range(4)]
        out.append(Poly4D(float(d), *polys))
    return out


def connect(uri: str, cache: str | None = None) -> tuple[SyncCrazyflie, float]:
    scf = SyncCrazyflie(uri, cf=Crazyflie(rw_cache=cache))
    t0 = time.monotonic()
    scf.open_link()
    scf.wait_for_params()  # fully connected: TOCs, memories, every parameter value
    return scf, time.monotonic() - t0


class Recorder(threading.Thread):
    """SyncLogger in a thread: (time ms, x, y, z, target x, y, z, mode) rows."""

    def __init__(self, scf):
        super().__init__(daemon=True)
        conf = LogConfig("path", period_in_ms=10)
        for name in ("stateEstimate.x", "stateEstimate.y", "stateEstimate.z",
                     "ctrltarget.x", "ctrltarget.y", "ctrltarget.z", "fc.mode"):
            conf.add_variable(name)
        self.logger = SyncLogger(scf, conf)
        self.rows: queue.Queue = queue.Queue()
        self.all: list[tuple] = []
        self.stop_flag = threading.Event()

    def run(self):
        with self.logger:
            for ts, data, _ in self.logger:
                v = (ts, data["stateEstimate.x"], data["stateEstimate.y"], data["stateEstimate.z"],
                     data["ctrltarget.x"], data["ctrltarget.y"], data["ctrltarget.z"], data["fc.mode"])
                self.all.append(v)
                self.rows.put(v)
                if self.stop_flag.is_set():
                    break

    def wait_mode(self, *modes: str, after=None) -> tuple:
        deadline = time.monotonic() + TIMEOUT
        want = {MODE[m] for m in modes}
        while time.monotonic() < deadline:
            try:
                row = self.rows.get(timeout=1.0)
            except queue.Empty:
                continue
            if row[7] in want and (after is None or row[0] > after):
                return row
        raise AssertionError(f"the vehicle never reported mode {modes} within {TIMEOUT} s")


def align_start(traj: Trajectory, rows: np.ndarray, t_first_ms: float) -> float:
    """The vehicle time (ms) the trajectory started at: within the log period before
    the first FOLLOW sample, where the vehicle's own setpoint (ctrltarget) matches
    the trajectory best."""
    best, best_t = np.inf, t_first_ms
    for t0 in np.arange(t_first_ms - 20.0, t_first_ms + 0.01, 0.25):
        tau = (rows[:, 0] - t0) * 1e-3
        m = (tau >= 0) & (tau <= traj.duration)
        err = np.sum((traj.evaluate(tau[m], 0)[0][:, :3] - rows[m, 4:7]) ** 2) / max(m.sum(), 1)
        if err < best:
            best, best_t = err, t0
    return best_t


def test_cflib_connects_uploads_and_flies_the_figure_eight(vehicle, tmp_path):
    uri = f"udp://127.0.0.1:{vehicle.crtp_port}"
    scf, t_connect = connect(uri, cache=str(tmp_path / "toc"))
    cf = scf.cf
    try:
        print(f"\nconnect through {uri} (TOCs, memories, {sum(len(g) for g in cf.param.values.values())} "
              f"parameters): {t_connect * 1e3:.0f} ms")
        assert cf.platform.get_protocol_version() == 12
        for name in ("stateEstimate.x", "stateEstimate.vz", "stateEstimate.yaw", "pm.vbat", "kalman.varPX"):
            assert cf.log.toc.get_element_by_complete_name(name) is not None, name
        assert cf.param.get_value("fc.trajCapacity") == "64"
        (tm,) = cf.mem.get_mems(MemoryElement.TYPE_TRAJ)
        assert tm.size == 64 * 132  # our capacity, as the vehicle reports it

        traj = read_csv(FIG8)
        tm.trajectory = pieces_of(traj)
        assert tm.write_data_sync()
        hl = cf.high_level_commander
        hl.define_trajectory(1, 0, traj.pieces)

        rec = Recorder(scf)
        rec.start()
        rec.wait_mode("idle")
        hl.takeoff(1.0, 2.0)
        rec.wait_mode("hover")
        hl.start_trajectory(1, time_scale=1.0)
        first = rec.wait_mode("follow")
        done = rec.wait_mode("hover", after=first[0])
        hl.land(0.0, 2.0)
        rec.wait_mode("landing", after=done[0])
        end = rec.wait_mode("idle", after=done[0])
        rec.stop_flag.set()
        rec.join(5.0)

        rows = np.array(rec.all, dtype=float)
        t0 = align_start(traj, rows, first[0])
        tau = (rows[:, 0] - t0) * 1e-3
        m = (tau >= 0) & (tau <= traj.duration)
        ref = traj.evaluate(tau[m], 0)[0][:, :3]
        rmse = float(np.sqrt(np.mean(np.sum((rows[m, 1:4] - ref) ** 2, axis=1))))
        print(f"figure-eight over CRTP: {m.sum()} logged samples, RMSE {rmse * 100:.2f} cm")
        assert m.sum() > 0.5 * traj.duration * 100  # the log block really streamed at ~100 Hz
        assert rmse < 0.05
        assert abs(end[3]) < 0.05 and end[7] == MODE["idle"]  # on the floor, motors off
    finally:
        scf.close_link()


def test_toc_cache_and_a_31_piece_upload(vehicle, tmp_path):
    uri = f"udp://127.0.0.1:{vehicle.crtp_port}"
    cache = str(tmp_path / "toc")
    scf, t_first = connect(uri, cache)
    scf.close_link()
    assert len(list((tmp_path / "toc").glob("*.json"))) == 2  # log and param TOC, by CRC
    scf, t_cached = connect(uri, cache)
    try:
        print(f"\nconnect: {t_first * 1e3:.0f} ms, with the TOC cache {t_cached * 1e3:.0f} ms")
        traj = read_csv(FIG8)
        idx = [k % traj.pieces for k in range(31)]  # the eight, then most of it again
        t31 = Trajectory(traj.durations[idx], traj.coeffs[idx])
        (tm,) = scf.cf.mem.get_mems(MemoryElement.TYPE_TRAJ)
        tm.trajectory = pieces_of(t31)
        t0 = time.monotonic()
        assert tm.write_data_sync()
        dt = time.monotonic() - t0
        print(f"31-piece upload ({31 * 132} bytes, {-(-31 * 132 // 24)} writes): {dt * 1e3:.0f} ms")
        # read back what the vehicle holds: byte for byte what cflib wrote
        got = {}
        ev = threading.Event()

        def on_read(mem, addr, data):
            got["data"] = bytes(data)
            ev.set()

        scf.cf.mem.mem_read_cb.add_callback(on_read)
        scf.cf.mem.read(tm, 0, 31 * 132)
        assert ev.wait(TIMEOUT)
        assert got["data"] == b"".join(bytes(p.pack()) for p in tm.trajectory)
    finally:
        scf.close_link()
