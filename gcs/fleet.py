"""The fleet: vehicles found by their Zenoh liveliness tokens, their telemetry, commands,
uploads and the synchronised start.

Every vehicle is reached through `fleet/<id>/mav/down` and heard on `fleet/<id>/mav/up`
(MAVLink 2 frames of the gcs dialect). The fleet keeps the latest estimate, true state
(SITL, component 25), setpoint and mode of each vehicle, writes every frame in both
directions to a tlog when asked, and counts link statistics: frame rate, loss (from the
MAVLink sequence numbers of each sender) and latency (TIMESYNC round trips).

Synchronised start: the offset of each vehicle's clock against the ground clock is
estimated by TIMESYNC (offset = tc1 - (ts1 + t_rx) / 2, taking the exchange with the
shortest round trip of several); the ground picks T on its own clock and sends each
vehicle "start at T + offset_i" in its own clock.

The ground clock is `clock.now_us()`: the monotonic clock of this machine for wall-clock
vehicles, the simulated time of the lock-step master (gcs.sitl.LockstepClock) for
lock-step ones.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque

import numpy as np

from gcs.link import dialect, frames, signing, transport
from gcs.link import upload as upload_mod


class WallClock:
    """The ground clock for wall-clock vehicles: CLOCK_MONOTONIC in microseconds."""

    lockstep = False

    def now_us(self) -> int:
        return time.monotonic_ns() // 1000

    def wait(self, seconds: float) -> None:
        time.sleep(seconds)


class Subscription:
    def __init__(self, vehicle, types):
        self.vehicle = vehicle
        self.types = set(types)
        self.q: queue.Queue = queue.Queue()

    def __enter__(self):
        with self.vehicle.lock:
            self.vehicle.subs.append(self)
        return self

    def __exit__(self, *exc):
        with self.vehicle.lock:
            if self in self.vehicle.subs:
                self.vehicle.subs.remove(self)

    def get(self, timeout: float | None = None):
        try:
            return self.q.get(timeout=timeout)
        except queue.Empty:
            return None


class Vehicle:
    """One vehicle as the fleet sees it."""

    def __init__(self, fleet: "Fleet", vehicle_id: int):
        self.fleet = fleet
        self.vehicle_id = vehicle_id
        self.dialect = dialect.load()
        self.mav = dialect.new_mavlink()
        self.rx = dialect.new_mavlink()
        if fleet.key is not None:
            signing.setup(self.mav, fleet.key)
            signing.setup(self.rx, fleet.key)
        self.lock = threading.RLock()
        self.send_lock = threading.Lock()
        self.subs: list[Subscription] = []
        self.reachable = False
        self.lost_events: list[float] = []
        self.estimate = self.truth = self.setpoint = None
        self.mode = None
        self.custom = {}
        self.heartbeat_t = None
        self.statustext: list[tuple[float, str]] = []
        self.frames_rx = self.bytes_rx = self.frames_tx = self.lost = self.bad = 0
        self._seq: dict[int, int] = {}
        self._rx_times: deque = deque(maxlen=2000)
        self.rtt_s: list[float] = []
        self.pub = fleet.session.declare_publisher(transport.down_key(vehicle_id))
        self.sub = fleet.session.declare_subscriber(transport.up_key(vehicle_id), self._on_up)

    # ---- sending ----
    def send(self, msg) -> None:
        with self.send_lock:
            buf = msg.pack(self.mav)
            self.mav.seq = (self.mav.seq + 1) % 256
            self.mav.total_packets_sent += 1
            self.frames_tx += 1
            if self.fleet.tlog is not None:
                self.fleet.tlog.write(bytes(buf))
            self.pub.put(bytes(buf))

    def subscribe(self, types) -> Subscription:
        return Subscription(self, types)

    # ---- receiving ----
    def _on_up(self, sample) -> None:
        data = sample.payload.to_bytes()
        now = time.monotonic()
        with self.lock:
            try:
                msgs = self.rx.parse_buffer(data) or []
            except Exception:
                self.bad += 1
                return
            for m in msgs:
                t = m.get_type()
                if t == "BAD_DATA":
                    self.bad += 1
                    continue
                self.frames_rx += 1
                buf = bytes(m.get_msgbuf())
                self.bytes_rx += len(buf)
                self._rx_times.append(now)
                self._count_seq(m)
                if self.fleet.tlog is not None:
                    self.fleet.tlog.write(buf)
                self._update(m, t, now)
                for s in self.subs:
                    if t in s.types:
                        s.q.put(m)

    def _count_seq(self, m) -> None:
        # one MAVLink channel (one sequence) per sending system: the SITL sends its
        # autopilot (1) and simulator (25) frames through the same channel
        key = m.get_srcSystem()
        seq = m.get_seq()
        last = self._seq.get(key)
        if last is not None:
            gap = (seq - last - 1) % 256
            if gap < 128:  # larger gaps are late (reordered) or repeated frames
                self.lost += gap
            else:
                return
        self._seq[key] = seq

    def _update(self, m, t: str, now: float) -> None:
        if t == "ODOMETRY":
            st = frames.odometry_to_state(m)
            if m.get_srcComponent() == dialect.TRUTH_COMPID:
                self.truth = st
            else:
                self.estimate = st
        elif t == "POSITION_TARGET_LOCAL_NED":
            self.setpoint = frames.position_target_to_setpoint(m)
        elif t == "HEARTBEAT" and m.get_srcComponent() == dialect.AUTOPILOT_COMPID:
            self.custom = dialect.decode_custom_mode(m.custom_mode)
            self.mode = self.custom["mode"]
            self.heartbeat_t = now
        elif t == "STATUSTEXT":
            self.statustext.append((now, m.text))

    # ---- commands ----
    def command(self, command: int, params=(0, 0, 0, 0, 0, 0, 0), *, timeout: float = 0.2,
                retries: int = 10) -> int:
        """COMMAND_LONG with retries until its COMMAND_ACK; returns the MAV_RESULT."""
        p = list(params) + [0.0] * (7 - len(params))
        with self.subscribe({"COMMAND_ACK"}) as q:
            for attempt in range(retries + 1):
                self.send(self.mav.command_long_encode(self.vehicle_id, 1, command, min(attempt, 255), *p))
                deadline = time.monotonic() + timeout
                while time.monotonic() < deadline:
                    m = q.get(max(0.0, deadline - time.monotonic()))
                    if m is not None and m.command == command:
                        return m.result
        raise TimeoutError(f"vehicle {self.vehicle_id}: no COMMAND_ACK for command {command}")

    def arm(self) -> int:
        return self.command(self.dialect.MAV_CMD_COMPONENT_ARM_DISARM, (1,))

    def disarm(self) -> int:
        return self.command(self.dialect.MAV_CMD_COMPONENT_ARM_DISARM, (0,))

    def emergency_stop(self) -> int:
        return self.command(self.dialect.MAV_CMD_COMPONENT_ARM_DISARM, (0, dialect.EMERGENCY_MAGIC))

    def takeoff(self, height: float) -> int:
        return self.command(self.dialect.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, height))

    def land(self) -> int:
        return self.command(self.dialect.MAV_CMD_NAV_LAND)

    def start_trajectory(self, start_us: int, scale: float = 1.0, upload_id: int = 0) -> int:
        sec, usec = divmod(int(start_us), 1_000_000)
        if sec >= 1 << 24:
            raise ValueError("start time beyond float32's exact integers")
        return self.command(self.dialect.MAV_CMD_GCS_TRAJECTORY_START,
                            (float(sec), float(usec), scale, float(upload_id)))

    def upload(self, pieces, **kw) -> upload_mod.UploadResult:
        return upload_mod.upload(self, pieces, **kw)

    def download(self, count: int, **kw):
        return upload_mod.download(self, count, **kw)

    # ---- time ----
    def timesync(self, clock, samples: int = 10, timeout: float = 0.1) -> tuple[int, float]:
        """(offset_us, rtt_s): vehicle clock minus ground clock, from the TIMESYNC
        exchange with the shortest round trip."""
        best = None
        with self.subscribe({"TIMESYNC"}) as q:
            for _ in range(samples):
                ts1 = clock.now_us() * 1000
                w0 = time.perf_counter()
                self.send(self.mav.timesync_encode(0, ts1))
                deadline = time.monotonic() + timeout
                while time.monotonic() < deadline:
                    m = q.get(max(0.0, deadline - time.monotonic()))
                    if m is not None and m.ts1 == ts1 and m.tc1 != 0:
                        t_rx = clock.now_us() * 1000
                        rtt = time.perf_counter() - w0
                        offset_ns = m.tc1 - (ts1 + t_rx) // 2
                        self.rtt_s.append(rtt)
                        if best is None or rtt < best[1]:
                            best = (offset_ns // 1000, rtt)
                        break
        if best is None:
            raise TimeoutError(f"vehicle {self.vehicle_id}: no TIMESYNC answer")
        return best

    # ---- statistics ----
    def link_stats(self) -> dict:
        with self.lock:
            times = list(self._rx_times)
        rate = 0.0
        if len(times) > 1 and times[-1] > times[0]:
            rate = (len(times) - 1) / (times[-1] - times[0])
        total = self.frames_rx + self.lost
        rtt = sorted(self.rtt_s)
        return {
            "frames_rx": self.frames_rx,
            "frames_tx": self.frames_tx,
            "rate_hz": rate,
            "lost": self.lost,
            "loss": self.lost / total if total else 0.0,
            "bad": self.bad,
            "latency_ms": (rtt[len(rtt) // 2] / 2 * 1e3) if rtt else None,
            "reachable": self.reachable,
            "link_losses": len(self.lost_events),
        }

    def close(self) -> None:
        try:
            self.sub.undeclare()
            self.pub.undeclare()
        except Exception:
            pass


class Fleet:
    def __init__(self, session=None, *, listen=None, connect=None, key: bytes | None = None,
                 tlog=None):
        self.own_session = session is None
        self.session = session or transport.open_session(listen, connect)
        self.key = key
        self.tlog = tlog
        self.lock = threading.RLock()
        self.vehicles: dict[int, Vehicle] = {}
        self.events: deque = deque(maxlen=1000)
        self.changed = threading.Condition(self.lock)
        self._hb_stop = threading.Event()
        self._hb_thread = None
        self.gcs_mav = dialect.new_mavlink()
        self.live = self.session.liveliness().declare_subscriber(
            "fleet/*", history=True, handler=self._on_liveliness)

    def _on_liveliness(self, sample) -> None:
        vid = transport.vehicle_id_of(sample.key_expr)
        if vid is None:
            return
        import zenoh

        with self.lock:
            v = self.vehicle(vid)
            if sample.kind == zenoh.SampleKind.PUT:
                v.reachable = True
                self.events.append((time.monotonic(), vid, "reachable"))
            else:
                v.reachable = False
                v.lost_events.append(time.monotonic())
                self.events.append((time.monotonic(), vid, "lost"))
            self.changed.notify_all()

    def vehicle(self, vid: int) -> Vehicle:
        with self.lock:
            if vid not in self.vehicles:
                self.vehicles[vid] = Vehicle(self, vid)
            return self.vehicles[vid]

    def reachable(self) -> list[int]:
        with self.lock:
            return sorted(v for v, o in self.vehicles.items() if o.reachable)

    def wait_for(self, ids, timeout: float = 10.0) -> None:
        deadline = time.monotonic() + timeout
        with self.lock:
            while not all(i in self.vehicles and self.vehicles[i].reachable for i in ids):
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"vehicles {sorted(set(ids) - set(self.reachable()))} not found")
                self.changed.wait(left)

    def wait_lost(self, vid: int, timeout: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout
        with self.lock:
            while self.vehicles.get(vid) is not None and self.vehicles[vid].reachable:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.changed.wait(left)
        return True

    def heartbeat(self, ids=None) -> None:
        """A ground HEARTBEAT to each vehicle (keeps their link-loss failsafe quiet)."""
        d = dialect.load()
        for vid in ids or list(self.vehicles):
            v = self.vehicles[vid]
            v.send(v.mav.heartbeat_encode(d.MAV_TYPE_GCS, d.MAV_AUTOPILOT_INVALID, 0, 0, d.MAV_STATE_ACTIVE))

    def start_heartbeats(self, period: float = 0.25, ids=None) -> None:
        def run():
            while not self._hb_stop.wait(period):
                try:
                    self.heartbeat(ids)
                except Exception:
                    pass

        self._hb_thread = threading.Thread(target=run, name="fleet-heartbeat", daemon=True)
        self._hb_thread.start()

    def sync_start(self, ids, clock, lead_s: float = 0.5, samples: int = 10, scale: float = 1.0,
                   upload_ids: dict | None = None) -> dict:
        """Estimates every clock offset, then sends each vehicle "start at T" in its own
        clock, T = now + lead_s on the ground clock. Returns {id: start_us (vehicle
        clock)}, plus the offsets and round trips under "_sync"."""
        offsets, rtts = {}, {}
        for vid in ids:
            offsets[vid], rtts[vid] = self.vehicles[vid].timesync(clock, samples)
        t_ground = clock.now_us() + int(lead_s * 1e6)
        starts = {}
        d = dialect.load()
        for vid in ids:
            starts[vid] = t_ground + offsets[vid]
            r = self.vehicles[vid].start_trajectory(starts[vid], scale,
                                                    (upload_ids or {}).get(vid, 0))
            if r != d.MAV_RESULT_ACCEPTED:
                raise RuntimeError(f"vehicle {vid}: start refused (MAV_RESULT {r})")
        return {"starts": starts, "offsets_us": offsets, "rtt_s": rtts, "t_ground_us": t_ground}

    def stats(self) -> dict:
        return {vid: v.link_stats() for vid, v in sorted(self.vehicles.items())}

    def close(self) -> None:
        self._hb_stop.set()
        if self._hb_thread:
            self._hb_thread.join(timeout=1)
        try:
            self.live.undeclare()
        except Exception:
            pass
        for v in list(self.vehicles.values()):
            v.close()
        if self.own_session:
            self.session.close()


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    d = np.asarray(a) - np.asarray(b)
    return float(np.sqrt(np.mean(np.sum(d * d, axis=-1))))
