"""Starting simulated vehicles: SITL processes (firmware/sitl, built into
build/firmware/sitl/sitl) and their bridges (`python -m gcs.link.bridge`), each bridge a
process with its own Zenoh session connected to the ground's listen endpoint.

    with Simulation(3, sensors="perfect", lockstep=True) as sim:
        fleet = Fleet(listen=[sim.endpoint]) ...

Lock-step: `LockstepClock` is the time master. The SITL processes advance only when it
grants time (a datagram on each one's clock port), all to the same simulated instant,
so the ground clock in lock-step is that simulated time. Wall clock: `WallClock`.

Vehicles stand on a line 1 m apart along x: vehicle i (1-based) at home (i - 1, 0, 0)
unless homes are given. Each gets a random vehicle-clock offset, so that the ground has
to estimate it (TIMESYNC) to start them in sync.
"""

from __future__ import annotations

import os
import random
import select
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path

from gcs.errors import InputError
from gcs.link import transport

REPO = Path(__file__).resolve().parents[1]
SENSORS = ("perfect", "uwb-toa", "uwb-tdoa", "mocap", "flow-laser")


def sitl_binary() -> Path:
    p = Path(os.environ.get("GCS_SITL_BINARY", REPO / "build" / "firmware" / "sitl" / "sitl"))
    if not p.exists():
        raise InputError(f"{p}: SITL binary not built (run `make firmware`)")
    return p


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
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    proc.kill()
    raise RuntimeError(f"{what} did not start: {err.strip()[-500:]}")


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
                 clock_offset_us: int = 0):
        if sensors not in SENSORS:
            raise InputError(f"--sensors: {sensors!r} is not one of {', '.join(SENSORS)}")
        args = [str(sitl_binary()), "--id", str(vehicle_id), "--remote-port", str(remote_port),
                "--sensors", sensors, "--params", params, "--home", ",".join(f"{h:.6f}" for h in home),
                "--seed", str(seed), "--telemetry-hz", str(telemetry_hz),
                "--clock-offset-us", str(int(clock_offset_us))]
        if lockstep:
            args.append("--lockstep")
        if key_file:
            args += ["--key-file", str(key_file)]
        self.vehicle_id = vehicle_id
        self.args = args
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        info = _read_ready(self.proc, f"SITL {vehicle_id}")
        self.mav_port = int(info["mav_port"])
        self.clock_port = int(info["clock_port"])
        self.boot_monotonic_us = int(info["boot_monotonic_us"])
        self.clock_offset_us = int(info["clock_offset_us"])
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


class BridgeProcess:
    def __init__(self, vehicle_id: int, connect: str, *, loss: float = 0.0, seed: int | None = None,
                 silence_timeout: float = 3.0):
        args = [sys.executable, "-m", "gcs.link.bridge", "--vehicle", str(vehicle_id),
                "--connect", connect, "--loss", str(loss), "--silence-timeout", str(silence_timeout)]
        if seed is not None:
            args += ["--seed", str(seed)]
        env = dict(os.environ)
        env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        info = _read_ready(self.proc, f"bridge {vehicle_id}", timeout=20.0)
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


class LockstepClock:
    """The time master of lock-step SITL processes: all advance to the same simulated
    instant; `now_us` is that instant (the ground clock in lock-step)."""

    lockstep = True

    def __init__(self, sitls: list[SitlProcess], before_step=None):
        self.sitls = sitls
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.t_us = 0
        self.before_step = before_step
        self.wall_s = 0.0

    def now_us(self) -> int:
        return self.t_us

    def advance_to(self, t_us: int, timeout: float = 30.0) -> None:
        t_us = (int(t_us) // 1000) * 1000
        if t_us <= self.t_us:
            return
        w0 = time.perf_counter()
        msg = struct.pack("<Q", t_us)
        waiting = {("127.0.0.1", s.clock_port) for s in self.sitls}
        for addr in waiting:
            self.sock.sendto(msg, addr)
        deadline = time.monotonic() + timeout
        while waiting:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"SITL did not reach t = {t_us} us")
            r, _, _ = select.select([self.sock], [], [], min(left, 0.5))
            if not r:
                # a grant lost? (UDP on loopback does not drop, but be safe) resend
                for addr in waiting:
                    self.sock.sendto(msg, addr)
                continue
            data, addr = self.sock.recvfrom(64)
            if len(data) == 8 and struct.unpack("<Q", data)[0] >= t_us:
                waiting.discard(addr)
        self.t_us = t_us
        self.wall_s += time.perf_counter() - w0

    def wait(self, seconds: float) -> None:
        """Advance simulated time by `seconds` (in steps, with the before_step hook)."""
        end = self.t_us + int(seconds * 1e6)
        step = 20_000
        while self.t_us < end:
            if self.before_step:
                self.before_step(self.t_us)
            self.advance_to(min(end, self.t_us + step))

    def close(self) -> None:
        self.sock.close()


class Simulation:
    """N SITL vehicles with their bridges, and the Zenoh endpoint the ground listens on."""

    def __init__(self, n: int = 1, *, sensors: str = "perfect", params: str = "crazyflie2",
                 lockstep: bool = True, loss: float = 0.0, key_file: str | None = None,
                 homes=None, seed: int = 1, telemetry_hz: float = 50.0, endpoint: str | None = None,
                 ids=None):
        if n < 1:
            raise InputError("--vehicles: at least 1")
        self.n = n
        self.ids = list(ids or range(1, n + 1))
        self.homes = [tuple(h) for h in homes] if homes else [(float(i), 0.0, 0.0) for i in range(n)]
        self.endpoint = endpoint or f"tcp/127.0.0.1:{transport.free_port()}"
        self.kw = dict(sensors=sensors, params=params, lockstep=lockstep, key_file=key_file,
                       telemetry_hz=telemetry_hz)
        self.loss = loss
        self.seed = seed
        self.lockstep = lockstep
        self.sitls: list[SitlProcess] = []
        self.bridges: list[BridgeProcess] = []
        self.clock = None

    def start(self) -> "Simulation":
        """Starts the bridges (which connect to self.endpoint: the ground must listen
        there; Zenoh retries the connection until it does) and the SITL processes."""
        rng = random.Random(self.seed)
        try:
            for i, vid in enumerate(self.ids):
                b = BridgeProcess(vid, self.endpoint, loss=self.loss,
                                  seed=None if self.loss == 0 else self.seed * 100 + vid,
                                  silence_timeout=3.0)
                self.bridges.append(b)
            for i, vid in enumerate(self.ids):
                offset = rng.randrange(1_000_000, 50_000_000)  # each vehicle its own clock
                s = SitlProcess(vid, self.bridges[i].udp_port, home=self.homes[i],
                                seed=self.seed * 1000 + vid, clock_offset_us=offset, **self.kw)
                self.sitls.append(s)
        except BaseException:
            self.stop()
            raise
        if self.lockstep:
            self.clock = LockstepClock(self.sitls)
        else:
            from gcs.fleet import WallClock

            self.clock = WallClock()
        return self

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def stop(self) -> None:
        for s in self.sitls:
            s.stop()
        for b in self.bridges:
            b.stop()
        if isinstance(self.clock, LockstepClock):
            self.clock.close()
