"""A fleet through a router (issue 14): N wall-clock SITL vehicles (default 20) at
50 Hz telemetry, their bridges in one process (--bridge site, the default: one Zenoh
session; --bridge vehicle: a process each), connected to `gcs router` (zenoh-python in router
mode, a process of its own on tcp/127.0.0.1, this machine's root network namespace),
and the ground a client of the router. With --hosts H > 1 the vehicles are split among H
vehicle-site network namespaces (gcs.netns: each its SITLs and site bridge, joined to the
router by a veth pair; needs root and iproute2), the router, the ground and the page in
the root namespace. The vehicles take off, fly a 4 s line started in sync, and land.

    loss          telemetry frames lost, from the MAVLink sequence numbers of each
                  sender (gcs.fleet link statistics), over everything received
    latency_ms    one way, vehicle to ground: the instant the ground's Zenoh callback
                  got an ODOMETRY frame minus the instant the SITL stamped it
                  (time_usec, its own clock turned into CLOCK_MONOTONIC from the boot
                  instant it printed; every process here shares that clock), p50/p99
                  over all vehicles' frames during the flight
    start_skew_ms spread of the instants the vehicles started the trajectory at, on
                  CLOCK_MONOTONIC (as gcs fly reports it)
    ui_frames_per_s  the page's telemetry consumer on a fleet's real subscriptions, in a
                  process of its own connected to the router (as `gcs serve --connect`):
                  gcs.ui.telemetry_feed.TelemetryFeed (what the Fleet tab runs) with a
                  VehicleView per vehicle on a viser server of its own (loopback, no
                  browser: the scene updates are made and queued as for the page;
                  drawing pixels is the browser's and `gcs bench ui` measures that),
                  drawn at the page's TELEMETRY_HZ.
                  received: estimate ODOMETRY frames that entered the page's state,
                  per vehicle and second of the flight window; drawn: draws that showed
                  a new estimate, per vehicle and second (draws_per_s: steps; a starved
                  machine draws less often, never drops a frame; draw_step_cpu_ms: the
                  CPU time of one step over all vehicles); lost: frames the stamping
                  subscriber (its own session) saw during the window that never
                  reached the page's state (matched by vehicle and time_usec; the
                  consumer waits up to 30 s for the window's last frame of each
                  vehicle: a frame later than that counts as lost);
                  min and mean over the vehicles
    cpu_cores     where the CPU went in the flight window (/proc): CPU seconds per
                  second of the SITL processes, the bridge processes, the router, the
                  page's consumer and the ground (this process), in all and per vehicle
                  (the SITLs' per_vehicle at N vehicles against 1: "10 vehicles should not
                  be slower per vehicle-second than 1")

A wall-clock figure on a shared machine: a benchmark, not a test."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time

NAME = "fleet"
HELP = "20 SITL vehicles at 50 Hz through a Zenoh router: loss, one-way latency, sync start skew"
ODOMETRY_MSGID = 331
TARGETS = {"vehicles": 20, "loss": 0.0, "latency_p99_ms": 5.0, "start_skew_ms": 1.0,
           "ui_frames_per_s": {"vehicles": 10, "received": 50.0, "lost": 0}}


HOSTS_NOTE = {False: "one network namespace: router, bridges, SITLs and ground on loopback",
              True: "vehicle-site network namespaces on this machine (gcs.netns), each with its SITLs and "
                    "site bridge, joined to the router (root namespace, with the ground and the page) over "
                    "veth pairs over tcp"}


def add_arguments(p) -> None:
    p.add_argument("--vehicles", type=int, default=20, help="SITL vehicles (default 20, at most 50)")
    p.add_argument("--telemetry-hz", type=float, default=50.0, help="telemetry rate of each vehicle (default 50)")
    p.add_argument("--bridge", choices=("site", "vehicle"), default="site",
                   help="site (default): one bridge process for all the vehicles (gcs.link.bridge.Site: one "
                   "Zenoh session, one receive loop, as one radio serves several Crazyflies); vehicle: a "
                   "bridge process, and Zenoh session, per vehicle")
    p.add_argument("--hosts", type=int, default=1,
                   help="1 (default): one network namespace; 2..4: the vehicles split among that many "
                   "vehicle-site namespaces joined through the router over veth pairs (root and iproute2)")
    p.add_argument("--no-ui", action="store_true",
                   help="leave the page's telemetry consumer out (ui_frames_per_s null): the link figures without its CPU")


def _start_router(port: int, more=()):
    """gcs router on tcp/127.0.0.1:port and the endpoints `more` (the sites' veth ends)."""
    from gcs.sitl import REPO, _read_ready

    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    listen = [a for e in (f"tcp/127.0.0.1:{port}", *more) for a in ("--listen", e)]
    proc = subprocess.Popen([sys.executable, "-m", "gcs.commands.router", *listen],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    _read_ready(proc, "router", timeout=20.0)
    return proc


class _PageFeed:
    """The page's telemetry consumer in a process of its own (python -m
    gcs.ui.telemetry_feed: a routed fleet session as `gcs serve --connect` opens, the
    Fleet tab's feed and VehicleViews), so that its work does not share this process'
    interpreter with the stamping subscriber whose latencies are the link's."""

    def __init__(self, endpoint: str, ids):
        import tempfile

        from gcs.sitl import REPO, _read_ready

        self.out = os.path.join(tempfile.mkdtemp(prefix="gcs-bench-page-"), "page.json")
        env = dict(os.environ)
        env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
        self.proc = subprocess.Popen([sys.executable, "-m", "gcs.ui.telemetry_feed", "--connect", endpoint,
                                      "--ids", ",".join(map(str, ids)), "--out", self.out],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        _read_ready(self.proc, "the page's telemetry consumer", timeout=60.0)

    def mark(self, name: str, payload: str = "") -> None:
        self.proc.stdin.write(f"{name} {payload}\n".encode())
        self.proc.stdin.flush()

    def figures(self, seen: dict, window_s: float) -> dict:
        """seen: vehicle id -> time_usec of the estimate frames stamped in the window."""
        import json

        if self.proc.poll() is None:  # the window's last frames: the consumer waits for them (30 s at most)
            self.mark("end", json.dumps({str(v): max(ts) for v, ts in seen.items() if ts}))
        self.close()
        with open(self.out) as f:
            doc = json.load(f)
        stamps = {int(v): set(ts) for v, ts in doc["stamps"].items()}
        got = {vid: len(seen.get(vid, set()) & st) for vid, st in stamps.items()}
        lost = sum(len(seen.get(vid, set()) - st) for vid, st in stamps.items())
        rx = [got[v] / window_s for v in sorted(got)]
        dr = [doc["drawn"][str(v)] / window_s for v in sorted(got)]
        return {"vehicles": len(rx), "draw_hz": doc["draw_hz"], "draws_per_s": doc["draws_per_s"],
                "draw_step_cpu_ms": doc["draw_step_cpu_ms"], "lost": lost,
                "received": {"min": min(rx), "mean": sum(rx) / len(rx)},
                "drawn": {"min": min(dr), "mean": sum(dr) / len(dr)}}

    def close(self) -> None:
        """Ends the window (if not yet) and waits for the consumer; twice is once."""
        if self.proc.poll() is None:
            try:
                self.mark("end")
                self.proc.stdin.close()
            except OSError:
                pass
            try:
                self.proc.wait(60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)


class _Stamps:
    """One-way latencies of the ODOMETRY frames on fleet/*/mav/up (a Zenoh subscriber
    of its own on the ground's session, stamping on arrival)."""

    def __init__(self, session, sitls):
        from gcs.link import transport
        from gcs.link.bridge import split_frames

        self.split = split_frames
        self.to_mono = {s.vehicle_id: s.vehicle_to_monotonic_us for s in sitls}
        self.lat_us: list[int] = []
        self.counts: dict[int, int] = {}
        self.seen: dict[int, set] = {}  # vehicle id -> time_usec of the estimate frames stamped
        self.on = False
        self.lock = threading.Lock()
        self.vehicle_id_of = transport.vehicle_id_of
        self.sub = session.declare_subscriber("fleet/*/mav/up", self._on)

    def _on(self, sample) -> None:
        t_rx = time.monotonic_ns() // 1000
        if not self.on:
            return
        vid = self.vehicle_id_of(str(sample.key_expr))
        conv = self.to_mono.get(vid)
        if conv is None:
            return
        for f in self.split(sample.payload.to_bytes()):
            if f[0] == 0xFD and len(f) >= 18 and int.from_bytes(f[7:10], "little") == ODOMETRY_MSGID:
                t_vehicle = int.from_bytes(f[10:18], "little")
                with self.lock:
                    self.lat_us.append(t_rx - conv(t_vehicle))
                    if f[6] != 25:  # the estimate's rate (the SITL's truth, component 25, rides beside)
                        self.counts[vid] = self.counts.get(vid, 0) + 1
                        self.seen.setdefault(vid, set()).add(t_vehicle)

    def close(self) -> None:
        self.sub.undeclare()


class _Sites:
    """Simulations in vehicle-site namespaces, seen by the bench as one (ids, SITL
    processes and bridges in one order; the ground a client of the router on loopback)."""

    def __init__(self, sims, endpoint: str):
        self.sims = sims
        self.endpoint = endpoint
        self.ids = [v for s in sims for v in s.ids]
        self.clock = None

    @property
    def sitls(self):
        return [p for s in self.sims for p in s.sitls]

    @property
    def bridges(self):
        return [b for s in self.sims for b in s.bridges]

    def start(self) -> "_Sites":
        for s in self.sims:
            s.start()
        return self

    def ground_session(self):
        from gcs.link import transport

        return transport.open_session(connect=[self.endpoint], routed=True)

    def attach(self, fleet, timeout: float = 30.0):
        """As Simulation.attach in wall-clock mode, for the vehicles of every site."""
        fleet.wait_for(self.ids, timeout=timeout)  # every site's vehicles
        self.clock = self.sims[0].attach(fleet, timeout=timeout)  # the wall clock, as a Simulation attaches it
        return self.clock

    def stop(self) -> None:
        for s in self.sims:
            s.stop()


def _simulation(n: int, hz: float, port: int, bridge: str, topo):
    """The vehicles: in this namespace (topo None), or split among topo's sites, each
    site's bridge a client of the router at its veth end; vehicle v at (v - 1, 0, 0)."""
    from gcs.sitl import Simulation

    if topo is None:
        return Simulation(n, lockstep=False, telemetry_hz=hz, connect=f"tcp/127.0.0.1:{port}", seed=5, bridge=bridge)
    roles = list(topo.roles)
    split = [[v for v in range(1, n + 1) if (v - 1) * len(roles) // n == k] for k in range(len(roles))]
    sims = [Simulation(len(ids), lockstep=False, telemetry_hz=hz, ids=ids, homes=[(v - 1.0, 0.0, 0.0) for v in ids],
                       connect=f"tcp/{topo.router_ip(role)}:{port}", netns=topo.namespaces[role], seed=5 + k,
                       bridge=bridge)
            for k, (role, ids) in enumerate(zip(roles, split))]
    return _Sites(sims, f"tcp/127.0.0.1:{port}")


def _topology(hosts: int, n: int):
    """None for one host, else the made gcs.netns.Topology of `hosts` sites (InputError
    where namespaces cannot be made)."""
    from gcs.errors import InputError
    from gcs.netns import Topology, refused

    if not 1 <= hosts <= min(4, n):
        raise InputError(f"--hosts: 1..{min(4, n)} (at most 4, and not more than --vehicles)")
    if hosts == 1:
        return None
    topo = Topology({f"s{k}": k for k in range(1, hosts + 1)}, net=215)
    why = refused(topo.tag)
    if why is not None:
        raise InputError(f"--hosts {hosts}: {why}")
    return topo.make()


def _line(duration: float = 4.0):
    import numpy as np

    from gcs.trajectory import Trajectory

    c = np.zeros((1, 4, 8))
    c[0, 2, 0] = 0.6
    c[0, 1, 1] = 0.5 / duration
    return Trajectory([duration], c)


def _cpu_s(pid: int) -> float | None:
    """CPU seconds (user + system, every thread) process `pid` has used (Linux /proc)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


class _Cpu:
    """Where the CPU went during the flight window: seconds per second of the window of
    each kind of process (SITL processes, bridge processes, the router, the page's
    consumer, the ground: this process, with the stamping subscriber)."""

    def __init__(self, sim, router, page):
        self.pids = {"sitl": [s.proc.pid for s in sim.sitls],
                     "bridges": sorted({b.proc.pid for b in sim.bridges}),
                     "router": [router.pid], "page": [page.proc.pid] if page is not None else [],
                     "ground": [os.getpid()]}
        self.t0, self.c0 = time.monotonic(), self._read()

    def _read(self) -> dict:
        return {k: [_cpu_s(p) for p in pids] for k, pids in self.pids.items()}

    def figures(self, n: int) -> dict:
        """{kind: {"cores": CPU s per s, "per_vehicle": that over n vehicles}}."""
        dt, c1 = time.monotonic() - self.t0, self._read()
        out = {}
        for k in self.pids:
            used = [b - a for a, b in zip(self.c0[k], c1[k]) if a is not None and b is not None]
            if used:
                out[k] = {"cores": round(sum(used) / dt, 4), "per_vehicle": round(sum(used) / dt / n, 4)}
        return out


def _fly(sim, fleet, stamps, page=None, cpu=None) -> dict:
    """Take off, start in sync, fly, land (gcs.flight's sequence); telemetry stamped
    from the synchronised start to the end of the line."""
    import numpy as np

    from gcs.flight_prep import HEARTBEAT_PERIOD_S, plan_flight
    from gcs.flight_prep import arm_and_take_off, wait_until

    ids = sim.ids
    clock = sim.attach(fleet, timeout=120.0)
    fleet.start_heartbeats(HEARTBEAT_PERIOD_S, ids)
    plan = plan_flight(_line(), np.zeros(3), len(ids))
    vs = {vid: fleet.vehicle(vid) for vid in ids}
    uploads = {vid: vs[vid].upload(plan.pieces[vid]) for vid in ids}
    arm_and_take_off(vs, {vid: plan.height for vid in ids}, clock)
    lost0 = {vid: vs[vid].lost for vid in ids}
    rx0 = {vid: vs[vid].frames_rx for vid in ids}
    if page is not None:
        page.mark("start")
    stamps.on = True
    t_flight = time.monotonic()
    cpu0 = cpu() if cpu is not None else None
    try:
        sync = fleet.sync_start(ids, clock, upload_ids={v: uploads[v].upload_id for v in ids})
        clock.wait(max(0.0, (sync["t_ground_us"] - clock.now_us()) / 1e6) + plan.trajectory.duration)
    except (TimeoutError, RuntimeError) as exc:  # a starved machine: TIMESYNC answers later than 0.1 s
        sync = {"error": str(exc)}
        clock.wait(plan.trajectory.duration)  # telemetry of the hover instead
    stamps.on = False
    window = time.monotonic() - t_flight
    used = cpu0.figures(len(ids)) if cpu0 is not None else None
    if page is not None:
        page.mark("window")  # the drawn counts' end; "end" (figures) names the window's last frames
    lost = sum(vs[v].lost - lost0[v] for v in ids)
    rx = sum(vs[v].frames_rx - rx0[v] for v in ids)
    try:  # the figures are taken; the SITL processes are stopped whatever happens here
        for vid in ids:
            vs[vid].land()
        wait_until(clock, lambda: all(vs[v].mode == "idle" for v in ids), 30.0)
    except TimeoutError:
        pass
    if "error" in sync:
        return {"lost": lost, "rx": rx, "window_s": window, "skew_ms": None, "reschedules": None,
                "sync_error": sync["error"], "cpu": used}
    inst = [sim.sitls[i].vehicle_to_monotonic_us(sync["starts"][v]) for i, v in enumerate(ids)]
    return {"lost": lost, "rx": rx, "window_s": window, "skew_ms": (max(inst) - min(inst)) / 1e3,
            "reschedules": sync["reschedules"], "sync_error": None, "cpu": used}


def _pct(xs, q: float):
    return None if not xs else xs[min(len(xs) - 1, int(q * len(xs)))]


def run(args) -> dict:
    from gcs.errors import InputError
    from gcs.fleet import Fleet
    from gcs.link import transport

    n = int(getattr(args, "vehicles", 20))
    hz = float(getattr(args, "telemetry_hz", 50.0))
    if not 1 <= n <= 50:
        raise InputError("--vehicles: 1..50")
    if not 1.0 <= hz <= 200.0:
        raise InputError("--telemetry-hz: 1..200")
    load0 = os.getloadavg()[0]  # the machine's other work, quoted beside the figures
    port = transport.free_port()
    hosts = int(getattr(args, "hosts", 1))
    topo = _topology(hosts, n)
    fleet = stamps = page = sim = router = None
    try:
        router = _start_router(port, [f"tcp/{topo.router_ip(r)}:{port}" for r in topo.roles] if topo else ())
        bridge = getattr(args, "bridge", "site")
        sim = _simulation(n, hz, port, bridge, topo)
        fleet = Fleet(sim.ground_session())
        fleet.own_session = True
        sim.start()
        # the stamps on a session of their own (their own receive thread): the link's
        # latency, not the wait behind the fleet's parsing of every frame
        stamp_session = transport.open_session(connect=[sim.endpoint], routed=True)
        stamps = _Stamps(stamp_session, sim.sitls)
        page = None if getattr(args, "no_ui", False) else _PageFeed(sim.endpoint, sim.ids)
        flown = _fly(sim, fleet, stamps, page, cpu=lambda: _Cpu(sim, router, page))
        lat = sorted(stamps.lat_us)
        rates = [stamps.counts.get(v, 0) / flown["window_s"] for v in sim.ids]
        return {
            "vehicles": n, "hosts": hosts, "telemetry_hz": hz, "bridge": bridge,
            "loss": flown["lost"] / (flown["rx"] + flown["lost"]) if flown["rx"] else None,
            "latency_ms": {"p50": _pct(lat, 0.5) / 1e3 if lat else None,
                           "p99": _pct(lat, 0.99) / 1e3 if lat else None,
                           "max": lat[-1] / 1e3 if lat else None, "samples": len(lat)},
            "start_skew_ms": flown["skew_ms"], "ui_frames_per_s": page.figures(stamps.seen, flown["window_s"]) if page else None,
            "odometry_hz_min": min(rates), "frames_rx": flown["rx"], "frames_lost": flown["lost"],
            "sync_reschedules": flown["reschedules"], "sync_error": flown["sync_error"],
            "cpu_cores": flown["cpu"],
            "window_s": flown["window_s"], "load_average_1min": [load0, os.getloadavg()[0]],
            "notes": {"hosts": HOSTS_NOTE[hosts > 1],
                      "ui_frames_per_s": "the page's telemetry consumer (python -m gcs.ui.telemetry_feed, a process "
                      "of its own on the router) drawing scene updates at the page's rate on a viser server "
                      "without a browser (gcs bench ui: the browser)"},
            "targets": TARGETS,
        }
    finally:
        if page is not None:
            page.close()
        if stamps is not None:
            stamps.close()
            stamp_session.close()
        if fleet is not None:
            fleet.close()
        if sim is not None:
            sim.stop()
        if router is not None:
            router.terminate()
            router.wait(5)
        if topo is not None:
            topo.remove()
