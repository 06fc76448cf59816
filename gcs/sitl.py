"""Starting simulated vehicles: SITL processes (firmware/sitl, built into
build/firmware/sitl/sitl) and their bridges (`python -m gcs.link.bridge`), each bridge a
process with its own Zenoh session connected to the ground's listen endpoint (or, with
bridge="site", one bridge process for all the vehicles: one session, one loop).

    with Simulation(3, sensors="perfect", lockstep=True) as sim:
        fleet = Fleet(listen=[sim.endpoint]) ...

Lock-step: a co-simulation. The SITL processes advance only when the ground's
`gcs.clocks.LockstepClock` grants time, with a SIM_CLOCK frame through each vehicle's
own link (Zenoh, bridge, UDP), so that a grant follows every ground frame sent before
it and its answer follows every vehicle frame produced up to it. `Simulation.attach`
gives the ground clock once the fleet has found the vehicles. Wall clock: `WallClock`.

Vehicles stand on a line 1 m apart along x: vehicle i (1-based) at home (i - 1, 0, 0)
unless homes are given. Each gets a random vehicle-clock offset, so that the ground has
to estimate it (TIMESYNC) to start them in sync.
"""

from __future__ import annotations

import os
import random
import select
import subprocess
import sys
import threading
import time

from pathlib import Path

from gcs import facts
from gcs.errors import InputError
from gcs.link import transport

REPO = Path(__file__).resolve().parents[1]
# mocap-cameras: the SITL makes no position measurement of its own; the ground's camera
# motion capture (gcs.mocap) sends it ATT_POS_MOCAP, as a lab's bridge would
SENSORS = ("perfect", "uwb-toa", "uwb-tdoa", "mocap", "flow-laser", "flow-laser+uwb-toa", "mocap-cameras")
# Table 6.1 (m): the UWB anchors the SITL ranges to (one source with the SITL's:
# firmware/shared/facts.toml); the web UI draws them.
UWB_ANCHORS_TABLE_6_1 = facts.UWB_ANCHORS_TABLE_6_1

# The SITL flies the firmware's own default gains (named gain sets: facts.toml, in C
# fc_params.c); rotor models of the SITL and controllers of the core.
ROTOR_MODELS = ("dc", "lag")
CONTROLLERS = facts.CONTROLLERS
# Rotor-speed control of the core (4.1-4.2); closed loop on the SITL's rotor sensors.
ROTOR_CONTROLS = facts.ROTOR_CONTROLS


# Simulation's bridges: a process per vehicle (its link can be killed alone), or one
# process for all the vehicles (gcs.link.bridge.Site: one Zenoh session, one loop)
BRIDGES = ("vehicle", "site")
MAX_SITL_ANCHORS = 8  # SITL_MAX_ANCHORS of firmware/sitl/sitl_sensors.h


def anchors_arg(anchors) -> str:
    """The SITL's --anchors X,Y,Z;X,Y,Z;... from positions (or {"position": ...} dicts)."""
    pos = [a["position"] if isinstance(a, dict) else a for a in anchors]
    if not 1 <= len(pos) <= MAX_SITL_ANCHORS:
        raise InputError(f"anchors: the SITL ranges to 1..{MAX_SITL_ANCHORS} anchors, got {len(pos)}")
    return ";".join(",".join(f"{float(v):.6f}" for v in p) for p in pos)


def sitl_binary() -> Path:
    p = Path(os.environ.get("GCS_SITL_BINARY", REPO / "build" / "firmware" / "sitl" / "sitl"))
    if not p.exists():
        raise InputError(f"{p}: SITL binary not built (run `make firmware`)")
    return p


def _die_with_parent() -> None:
    """In the child before exec: ask Linux to SIGTERM it when its parent dies, so a
    killed ground station never leaves vehicles and bridges running. (The signal
    follows the thread that started the child: start them from a long-lived thread.)"""
    try:
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def _read_ready(proc: subprocess.Popen, what: str, timeout: float = 10.0) -> dict:
    deadline = time.monotonic() + timeout
    buf = b""
    fd = proc.stdout.fileno()
    while time.monotonic() < deadline:
        r, _, _ = select.select([fd], [], [], 0.1)
        if r:
            chunk = os.read(fd, 4096)
            if not chunk:
                break
            buf += chunk
            for line in buf.split(b"\n"):
                if line.startswith(b"READY"):
                    rest = buf.split(line, 1)[1].lstrip(b"\n")
                    fields = dict(kv.split("=", 1) for kv in line.decode().split()[1:])
                    fields["_rest"] = rest
                    return fields
        if proc.poll() is not None:
            break
    # killed first: reading the stderr of a process still running (one too slow to say
    # READY on a starved machine) would wait for it forever
    proc.kill()
    proc.wait()
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    raise RuntimeError(f"{what} did not start within {timeout:g} s: {err.strip()[-500:]}")


class _Console(threading.Thread):
    """Collects a child's stdout lines (the SITL's MODE lines)."""

    def __init__(self, proc, initial: bytes = b""):
        super().__init__(daemon=True)
        self.proc = proc
        self.lines: list[str] = []
        self._partial = initial
        self.lock = threading.Lock()
        self._take(b"")
        self.start()

    def _take(self, chunk: bytes) -> None:
        self._partial += chunk
        *done, self._partial = self._partial.split(b"\n")
        with self.lock:
            self.lines += [d.decode(errors="replace") for d in done if d]

    def run(self) -> None:
        fd = self.proc.stdout.fileno()
        while True:
            try:
                chunk = os.read(fd, 4096)
            except OSError:
                return
            if not chunk:
                return
            self._take(chunk)

    def snapshot(self) -> list[str]:
        with self.lock:
            return list(self.lines)


class SitlProcess:
    def __init__(self, vehicle_id: int, remote_port: int, *, sensors: str = "perfect",
                 params: str = "crazyflie2", home=(0.0, 0.0, 0.0), lockstep: bool = False,
                 seed: int = 1, key_file: str | None = None, telemetry_hz: float = 50.0,
                 clock_offset_us: int = 0, rotor_tau: float | None = None,
                 overrides: dict | None = None, crtp_port: int | None = None,
                 rotor_model: str = "dc", controller: str = "se3",
                 rotor_control: str | None = None, volume=None, anchors=None, netns: str | None = None):
        if sensors not in SENSORS:
            raise InputError(f"--sensors: {sensors!r} is not one of {', '.join(SENSORS)}")
        if rotor_model not in ROTOR_MODELS:
            raise InputError(f"--rotor-model: {rotor_model!r} is not one of {', '.join(ROTOR_MODELS)}")
        if controller not in CONTROLLERS:
            raise InputError(f"--controller: {controller!r} is not one of {', '.join(CONTROLLERS)}")
        if rotor_control is not None and rotor_control not in ROTOR_CONTROLS:
            raise InputError(f"--rotor-control: {rotor_control!r} is not one of {', '.join(ROTOR_CONTROLS)}")
        self.rotor_model, self.controller = rotor_model, controller
        args = [str(sitl_binary()), "--id", str(vehicle_id), "--remote-port", str(remote_port),
                "--sensors", sensors, "--params", params, "--home", ",".join(f"{h:.6f}" for h in home),
                "--seed", str(seed), "--telemetry-hz", str(telemetry_hz),
                "--clock-offset-us", str(int(clock_offset_us))]
        if lockstep:
            args.append("--lockstep")
        if rotor_tau:
            args += ["--rotor-tau", str(rotor_tau)]
        args += ["--rotor-model", rotor_model, "--controller", controller]
        if rotor_control:  # None: the parameter set's (open-loop), or a --param override
            args += ["--rotor-control", rotor_control]
        for k, v in (overrides or {}).items():
            args += ["--param", f"{k}={v}"]
        if key_file:
            args += ["--key-file", str(key_file)]
        if volume is not None:  # the flight volume the vehicle accepts trajectories in
            lo, hi = volume
            args += ["--volume", ",".join(f"{float(v):.6f}" for v in (*lo, *hi))]
        if anchors is not None:  # the UWB anchors ((x, y, z), ...), else Table 6.1
            args += ["--anchors", anchors_arg(anchors)]
        if crtp_port is not None:  # CRTP over UDP beside MAVLink (cflib's udp://); 0: a free port
            args += ["--crtp-port", str(int(crtp_port))]
        self.vehicle_id = vehicle_id
        self.args = args
        self.proc = subprocess.Popen(netns_prefix(netns) + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=_die_with_parent)
        info = _read_ready(self.proc, f"SITL {vehicle_id}")
        self.mav_port = int(info["mav_port"])
        self.boot_monotonic_us = int(info["boot_monotonic_us"])
        self.clock_offset_us = int(info["clock_offset_us"])
        self.crtp_port = int(info.get("crtp_port", 0)) or None
        self.console = _Console(self.proc, info["_rest"])

    def modes(self) -> list[dict]:
        out = []
        for line in self.console.snapshot():
            if line.startswith("MODE "):
                parts = line.split()
                d = dict(kv.split("=", 1) for kv in parts[2:])
                out.append({"mode": parts[1], "t_us": int(d["t_us"]), "link_lost": int(d["link_lost"]),
                            "z": float(d["z"]), "landed": d["landed"] == "1"})
        return out

    def vehicle_to_monotonic_us(self, t_vehicle_us: int) -> int:
        """Wall-clock SITL: the CLOCK_MONOTONIC instant of a vehicle time."""
        return self.boot_monotonic_us + t_vehicle_us - self.clock_offset_us

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(2)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(2)


def _bridge_process(vehicle_ids, connect: str, loss: float, seed: int | None, silence_timeout: float,
                    lockstep: bool, netns: str | None, routed: bool) -> tuple[subprocess.Popen, dict]:
    """python -m gcs.link.bridge for `vehicle_ids` (one: a vehicle's bridge; several: a
    site), started; (the process, its READY fields)."""
    args = netns_prefix(netns) + [sys.executable, "-m", "gcs.link.bridge"]
    for vid in vehicle_ids:
        args += ["--vehicle", str(vid)]
    args += ["--connect", connect, "--loss", str(loss), "--silence-timeout", str(silence_timeout)]
    if seed is not None:
        args += ["--seed", str(seed)]
    if lockstep:
        args.append("--lockstep")
    if routed:  # `connect` is a router
        args.append("--routed")
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            preexec_fn=_die_with_parent)
    what = f"bridge {vehicle_ids[0]}" if len(vehicle_ids) == 1 else f"site bridge {vehicle_ids}"
    return proc, _read_ready(proc, what, timeout=20.0)


class BridgeProcess:
    def __init__(self, vehicle_id: int, connect: str, *, loss: float = 0.0, seed: int | None = None,
                 silence_timeout: float = 3.0, lockstep: bool = False, netns: str | None = None,
                 routed: bool = False):
        self.proc, info = _bridge_process([vehicle_id], connect, loss, seed, silence_timeout, lockstep,
                                          netns, routed)
        self.udp_port = int(info["udp_port"])

    def kill(self) -> None:
        """An abrupt link cut: the process dies, its Zenoh session with it."""
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(2)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(3)
            except subprocess.TimeoutExpired:
                self.kill()


class SiteBridgeProcess(BridgeProcess):
    """The bridges of several vehicles in one process (gcs.link.bridge.Site: one Zenoh
    session, one receive loop); `links` gives each vehicle's view of it. Fault
    injection: vehicle i seeded with seed + i."""

    def __init__(self, vehicle_ids, connect: str, *, loss: float = 0.0, seed: int | None = None,
                 silence_timeout: float = 3.0, lockstep: bool = False, netns: str | None = None,
                 routed: bool = False):
        self.proc, info = _bridge_process(list(vehicle_ids), connect, loss, seed, silence_timeout, lockstep,
                                          netns, routed)
        if "udp_ports" in info:
            ports = dict(kv.split(":") for kv in info["udp_ports"].split(","))
        else:  # a site of one vehicle is the plain bridge (READY udp_port=PORT)
            ports = {str(vehicle_ids[0]): info["udp_port"]}
        self.links = [SiteLink(self, int(vid), int(ports[str(vid)])) for vid in vehicle_ids]


class SiteLink:
    """One vehicle's link through a site's bridge process (Simulation.bridges entry)."""

    def __init__(self, site: SiteBridgeProcess, vehicle_id: int, udp_port: int):
        self.site, self.vehicle_id, self.udp_port = site, vehicle_id, udp_port
        self.proc = site.proc

    def kill(self) -> None:
        raise RuntimeError(f"vehicle {self.vehicle_id}: its bridge is a site's, shared with other vehicles; "
                           "killing it would cut them all (a per-vehicle bridge: Simulation(bridge='vehicle'))")

    def stop(self) -> None:
        self.site.stop()


def netns_prefix(netns: str | None) -> list[str]:
    """The command prefix that runs a process in network namespace `netns` (a vehicle
    site of a fleet across hosts, tests/test_netns.py), or none."""
    return [] if netns is None else ["ip", "netns", "exec", str(netns)]


class Simulation:
    """N SITL vehicles with their bridges, and the Zenoh endpoint the ground listens on.

    Across hosts: `connect` names a Zenoh router (gcs router) instead; the bridges and
    the ground (`ground_session()`) connect to it. `netns`: the SITL processes and the
    bridges run in that network namespace (a vehicle site), the SITL talking UDP on the
    namespace's own 127.0.0.1 to its bridge."""

    def __init__(self, n: int = 1, *, sensors: str = "perfect", params: str = "crazyflie2",
                 lockstep: bool = True, loss: float = 0.0, key_file: str | None = None,
                 homes=None, seed: int = 1, telemetry_hz: float = 50.0, endpoint: str | None = None,
                 ids=None, rotor_tau: float | None = None, overrides: dict | None = None,
                 crtp_port: int | None = None,
                 rotor_model: str = "dc", controller: str = "se3", rotor_control: str | None = None,
                 volume=None, anchors=None, connect: str | None = None, netns: str | None = None,
                 bridge: str = "vehicle"):
        if n < 1:
            raise InputError("--vehicles: at least 1")
        if connect is not None and endpoint is not None:
            raise InputError("--connect: the ground either listens (endpoint) or connects to a router, not both")
        if bridge not in BRIDGES:
            raise InputError(f"bridge: {bridge!r} is not one of {', '.join(BRIDGES)}")
        self.bridge = bridge
        self.routed = connect is not None
        self.netns = netns
        if connect is not None:
            endpoint = transport.check_endpoint(connect)
        self.n = n
        self.ids = list(ids or range(1, n + 1))
        self.homes = [tuple(h) for h in homes] if homes else [(float(i), 0.0, 0.0) for i in range(n)]
        self.endpoint = endpoint or f"tcp/127.0.0.1:{transport.free_port()}"
        self.kw = dict(sensors=sensors, params=params, lockstep=lockstep, key_file=key_file,
                       telemetry_hz=telemetry_hz, rotor_tau=rotor_tau,
                       overrides=overrides, rotor_model=rotor_model, controller=controller,
                       rotor_control=rotor_control, volume=volume, anchors=anchors)
        self.loss = loss
        self.seed = seed
        self.lockstep = lockstep
        self.crtp_port = crtp_port  # vehicle i (from 0) answers CRTP on crtp_port + i
        self.sitls: list[SitlProcess] = []
        self.bridges: list = []  # per vehicle (in ids order): a BridgeProcess or a SiteLink
        self.clock = None

    def start(self) -> "Simulation":
        """Starts the bridges (which connect to self.endpoint: the ground must listen
        there; Zenoh retries the connection until it does) and the SITL processes."""
        rng = random.Random(self.seed)
        try:
            self._start_bridges()
            for i, vid in enumerate(self.ids):
                offset = rng.randrange(1_000_000, 50_000_000)  # each vehicle its own clock
                s = SitlProcess(vid, self.bridges[i].udp_port, home=self.homes[i],
                                seed=self.seed * 1000 + vid, clock_offset_us=offset,
                                crtp_port=None if self.crtp_port is None else self.crtp_port + i,
                                netns=self.netns, **self.kw)
                self.sitls.append(s)
        except BaseException:
            self.stop()
            raise
        if not self.lockstep:  # known now; lock-step's comes with attach()
            from gcs.clocks import WallClock

            self.clock = WallClock()
        return self

    def _start_bridges(self) -> None:
        """A bridge process per vehicle, or one site process for all (the same seeds)."""
        seed = None if self.loss == 0 else self.seed * 100
        kw = dict(loss=self.loss, silence_timeout=3.0, lockstep=self.lockstep, netns=self.netns,
                  routed=self.routed)
        if self.bridge == "site":
            self.bridges += SiteBridgeProcess(self.ids, self.endpoint, seed=seed, **kw).links
            return
        for vid in self.ids:
            self.bridges.append(BridgeProcess(vid, self.endpoint, seed=None if seed is None else seed + vid, **kw))

    def ground_session(self):
        """The ground's Zenoh session: listening on self.endpoint, or (routed) a client
        of the router there."""
        if self.routed:
            return transport.open_session(connect=[self.endpoint], routed=True)
        return transport.open_session(listen=[self.endpoint])

    def attach(self, fleet, before_step=None, timeout: float = 30.0):
        """Finds the vehicles on `fleet` and returns the ground clock they run on (also
        `self.clock`, and the clock of every wait of the fleet): lock-step, the master
        of their simulated time (before_step(t_us) runs before each grant); otherwise
        the wall clock."""
        from gcs.clocks import LockstepClock, WallClock

        fleet.wait_for(self.ids, timeout=timeout)
        if self.lockstep:
            self.clock = LockstepClock(fleet, self.ids, before_step)
        else:
            self.clock = WallClock()
            fleet.attach_clock(self.clock)
        return self.clock

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def stop(self) -> None:
        for s in self.sitls:
            s.stop()
        for b in self.bridges:
            b.stop()
