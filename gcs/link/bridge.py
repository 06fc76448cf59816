"""Bridge: MAVLink over UDP (a SITL) or serial (a radio) <-> Zenoh.

Frames are forwarded unchanged (checksums and signatures hold end to end): each UDP
datagram from the vehicle is published on `fleet/<id>/mav/up`, each sample on
`fleet/<id>/mav/down` is sent to the vehicle. A liveliness token `fleet/<id>` is held
while the vehicle is heard (declared at its first frame, withdrawn after
`silence_timeout` s without one).

UDP: the bridge binds 127.0.0.1:udp_port (0: a free one) and sends to the address the
vehicle's frames come from (or to 127.0.0.1:vehicle_port when given). Only 127.0.0.1.

Fault injection (`loss` = P, for tests): every frame, in both directions, is dropped
with probability P; of the frames that pass, P/2 are duplicated and P/2 are held back
and sent after the next frame (reordering). Datagrams are split into their frames
first, so the unit of loss is the MAVLink frame.

Lock-step (`--lockstep`): the SIM_CLOCK frames of the co-simulation clock ride on the
same path and are never dropped, duplicated or delayed; frames held back for
reordering go out before the next clock frame (late, never past the instant they were
due), and nothing is released by the wall clock, so loss and reordering are a function
of the seeded generator and the frame sequence alone. A grant with its cut flag set
cuts the link (every other frame dropped both ways, the liveliness token withdrawn)
until a grant without it. The silence timeout does not apply: a paused vehicle is
silent by design.

    python -m gcs.link.bridge --vehicle 1 [--udp-port 0] [--connect tcp/127.0.0.1:7447]

A site (`--vehicle 1 --vehicle 2 ...`, class Site): the bridges of several vehicles in
one process, on one Zenoh session and one receive loop.
"""

from __future__ import annotations

import argparse
import random
import select
import selectors
import socket
import sys
import threading
import time

from gcs.link import transport

SIM_CLOCK_MSGID = 52010  # gcs.xml
_CLOCK_FLAGS_AT = 10 + 9  # v2 header, then time_usec (8) and target_system (1)
# The receive loop waits for a datagram this long at most when nothing is due (it used
# to poll every 2 ms: 500 wake-ups a second per bridge, most of an idle bridge's CPU),
# and HELD_POLL_S while fault injection may hold frames back (released 3 ms late).
IDLE_POLL_S = 0.25
HELD_POLL_S = 0.002


def drain_wakeups(sock) -> None:
    """Empties the wake-up socket of a receive loop."""
    try:
        while sock.recv(4096, socket.MSG_DONTWAIT):
            pass
    except (BlockingIOError, OSError):
        pass


def clock_flags(frame: bytes) -> int | None:
    """The flags of a SIM_CLOCK frame, None for any other frame (MAVLink 2 trims
    trailing zero bytes of the payload, so a short frame has flags 0)."""
    if len(frame) < 12 or frame[0] != 0xFD or int.from_bytes(frame[7:10], "little") != SIM_CLOCK_MSGID:
        return None
    return frame[_CLOCK_FLAGS_AT] if frame[1] > 9 else 0


def split_frames(data: bytes) -> list[bytes]:
    """Splits a datagram into MAVLink 1/2 frames by their headers (no CRC check)."""
    out, i, n = [], 0, len(data)
    while i < n:
        stx = data[i]
        if stx == 0xFD and i + 10 <= n:
            length = data[i + 1] + 12 + (13 if data[i + 2] & 1 else 0)
        elif stx == 0xFE and i + 6 <= n:
            length = data[i + 1] + 8
        else:
            i += 1
            continue
        out.append(data[i:i + length])
        i += length
    return out


class Faults:
    """Loss, duplication and reordering of frames (thread-safe)."""

    def __init__(self, loss: float = 0.0, seed: int | None = None):
        if not 0.0 <= loss < 1.0:
            raise ValueError("loss must be in [0, 1)")
        self.loss = loss
        self.rng = random.Random(seed)
        self.lock = threading.Lock()
        self.held: list[tuple[float, bytes]] = []
        self.dropped = self.duplicated = self.reordered = self.passed = 0

    @property
    def active(self) -> bool:
        return self.loss > 0.0

    def process(self, frame: bytes) -> list[bytes]:
        with self.lock:
            out = []
            r = self.rng.random()
            if r < self.loss:
                self.dropped += 1
            else:
                r2 = self.rng.random()
                if r2 < self.loss / 2:
                    out += [frame, frame]
                    self.duplicated += 1
                elif r2 < self.loss:
                    self.held.append((time.monotonic(), frame))
                    self.reordered += 1
                    return out
                else:
                    out.append(frame)
            self.passed += len(out)
            if out and self.held:  # held frames go after this one
                out += [f for _, f in self.held]
                self.held.clear()
            return out

    def release(self) -> list[bytes]:
        """Every held frame, now (lock-step: before the next clock frame)."""
        with self.lock:
            out = [f for _, f in self.held]
            self.held.clear()
            return out

    def expired(self, age: float = 0.003) -> list[bytes]:
        """Held frames older than `age` s (so a frame held at the end of a burst is
        late, not lost)."""
        with self.lock:
            now = time.monotonic()
            old = [f for t, f in self.held if now - t >= age]
            self.held = [(t, f) for t, f in self.held if now - t < age]
            return old


class Bridge:
    """One vehicle's bridge (UDP or serial) on a Zenoh session of its own (or `session`),
    with a receive thread of its own (loop=False: a Site runs its receive loop)."""

    def __init__(self, vehicle_id: int, *, udp_port: int = 0, vehicle_port: int | None = None,
                 serial: str | None = None, baud: int = 57600,
                 listen: list[str] | None = None, connect: list[str] | None = None,
                 loss: float = 0.0, seed: int | None = None, silence_timeout: float = 3.0,
                 session=None, lockstep: bool = False, routed: bool = False, loop: bool = True):
        self.vehicle_id = vehicle_id
        self.lockstep = lockstep
        self.silence_timeout = silence_timeout
        self.faults_up = Faults(loss, None if seed is None else seed * 2 + 1)
        self.faults_down = Faults(loss, None if seed is None else seed * 2 + 2)
        self.own_session = session is None
        # routed: a client of the router at `connect`, on the short lease that makes a
        # cut link show as lost (gcs.link.transport.ROUTED_LEASE_MS)
        self.session = session or transport.open_session(listen, connect, routed=routed)
        self.pub = transport.declare_link_publisher(self.session, transport.up_key(vehicle_id))
        self.token = None
        self.last_heard = 0.0
        self.stats = {"up_frames": 0, "down_frames": 0, "up_bytes": 0, "down_bytes": 0}
        self.serial = None
        self.sock = None
        self.peer = ("127.0.0.1", vehicle_port) if vehicle_port else None
        if serial:
            self._open_serial(serial, baud)
        else:
            self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            self.sock.bind(("127.0.0.1", udp_port))
            self.udp_port = self.sock.getsockname()[1]
        self.cut = threading.Event()  # set: the link is cut (nothing forwarded)
        self.stop_event = threading.Event()
        self._wake_r, self._wake_w = socket.socketpair()  # wakes the receive loop (cut, close)
        self.sub = self.session.declare_subscriber(transport.down_key(vehicle_id), self._on_down)
        self.thread = None
        if loop:
            self.thread = threading.Thread(target=self._run, name=f"bridge-{vehicle_id}", daemon=True)
            self.thread.start()

    # --- serial ---
    def _open_serial(self, device: str, baud: int) -> None:
        try:
            from pymavlink import mavutil
        except ImportError as exc:  # pragma: no cover
            raise RuntimeError("serial bridging needs pymavlink") from exc
        self.serial = mavutil.mavlink_connection(device, baud=baud, source_system=255)
        self.udp_port = None

    # --- directions ---
    def _to_vehicle(self, frame: bytes) -> None:
        if self.serial is not None:
            self.serial.write(frame)
        elif self.peer is not None:
            self.sock.sendto(frame, self.peer)

    def _on_down(self, sample) -> None:
        data = sample.payload.to_bytes()
        if self.lockstep:
            for f in self._lockstep_frames(data, self.faults_down, down=True):
                self._count_down(f)
            return
        if self.cut.is_set():
            return
        frames = [data]
        if self.faults_down.active:
            frames = [f for fr in split_frames(data) for f in self.faults_down.process(fr)]
        for f in frames:
            self._count_down(f)

    def _count_down(self, f: bytes) -> None:
        self.stats["down_frames"] += 1
        self.stats["down_bytes"] += len(f)
        self._to_vehicle(f)

    def _lockstep_frames(self, data: bytes, faults: Faults, down: bool) -> list[bytes]:
        """The frames of a datagram to forward in lock-step: clock frames always (after
        any held frame), the others through the cut and the fault injection."""
        out = []
        for fr in split_frames(data):
            flags = clock_flags(fr)
            if flags is None:
                if not self.cut.is_set():
                    out += faults.process(fr) if faults.active else [fr]
                continue
            held = faults.release()
            if not self.cut.is_set():
                out += held
            if down:  # the ground's grant says whether the link is cut from now on
                self.cut_link(bool(flags & 1))
            out.append(fr)
        return out

    def _up(self, data: bytes) -> None:
        self.last_heard = time.monotonic()
        if self.token is None and not self.cut.is_set():
            self.token = self.session.liveliness().declare_token(transport.liveliness_key(self.vehicle_id))
        if self.lockstep:
            if self.cut.is_set() and clock_flags(data) is None:
                return  # cut: only the clock's answer (alone in its datagram) goes on
            for f in self._lockstep_frames(data, self.faults_up, down=False):
                self._publish(f)
            return
        if self.cut.is_set():
            return
        if self.faults_up.active:
            for fr in split_frames(data):
                for f in self.faults_up.process(fr):
                    self._publish(f)
        else:
            self._publish(data)

    def _publish(self, data: bytes) -> None:
        self.stats["up_frames"] += 1
        self.stats["up_bytes"] += len(data)
        self.pub.put(data)

    def _run(self) -> None:
        while not self.stop_event.is_set():
            if self.serial is not None:
                m = self.serial.recv_msg()
                if m is None:
                    time.sleep(0.001)
                else:
                    self._up(bytes(m.get_msgbuf()))
            else:
                r, _, _ = select.select([self.sock, self._wake_r], [], [], self._poll_timeout())
                if self._wake_r in r:
                    drain_wakeups(self._wake_r)
                if self.sock in r:
                    self._receive()
            self._housekeeping()

    def _receive(self) -> None:
        """Every datagram queued on the UDP socket, up."""
        while True:
            try:
                data, addr = self.sock.recvfrom(65536, socket.MSG_DONTWAIT)
            except BlockingIOError:
                return
            if addr[0] != "127.0.0.1":
                continue
            self.peer = addr
            self._up(data)

    def _poll_timeout(self) -> float:
        """How long the loop may wait for a datagram: the age at which held frames are
        released while fault injection runs (wall clock), else until the silence
        timeout is due, at most IDLE_POLL_S (a cut, a resume and close wake it at once)."""
        if not self.lockstep and (self.faults_up.active or self.faults_down.active):
            return HELD_POLL_S
        if self.token is not None and not self.lockstep:
            due = self.last_heard + self.silence_timeout - time.monotonic()
            return min(IDLE_POLL_S, max(0.0, due) + 0.001)
        return IDLE_POLL_S

    def _housekeeping(self) -> None:
        """Held frames that are due (wall clock), and the liveliness token withdrawn
        when the link is cut or the vehicle went silent."""
        if not self.lockstep:  # lock-step releases held frames at the next clock frame
            for f in self.faults_up.expired():
                if not self.cut.is_set():
                    self._publish(f)
            for f in self.faults_down.expired():
                if not self.cut.is_set():
                    self._to_vehicle(f)
        silent = not self.lockstep and time.monotonic() - self.last_heard > self.silence_timeout
        if self.token is not None and (self.cut.is_set() or silent):
            self.token.undeclare()
            self.token = None

    def cut_link(self, cut: bool = True) -> None:
        """Stops (or resumes) forwarding in both directions, as a radio going out of
        range would; the liveliness token goes with it."""
        if cut:
            self.cut.set()
        else:
            self.cut.clear()
        self._wake()

    def _wake(self) -> None:
        try:
            self._wake_w.send(b"x", socket.MSG_DONTWAIT)
        except (BlockingIOError, OSError):  # full (a wake-up is pending anyway) or closed
            pass

    def close(self) -> None:
        self.stop_event.set()
        self._wake()
        if self.thread is not None:
            self.thread.join(timeout=2)
        try:
            if self.token is not None:
                self.token.undeclare()
            self.sub.undeclare()
        except Exception:
            pass
        if self.sock:
            self.sock.close()
        self._wake_r.close()
        self._wake_w.close()
        if self.own_session:
            self.session.close()


class Site:
    """The bridges of several vehicles (a vehicle site: the SITL processes of one host,
    or the Crazyflies one radio serves) in one process: one Zenoh session, one receive
    loop over every vehicle's UDP socket. Each vehicle's link is a Bridge as above (its
    own keys, liveliness token, fault injection seeded with seed + its id, lock-step
    handling and cut), so a site behaves as that many bridges; it costs one session and
    one thread's wake-ups instead of one per vehicle (issue 14: 20 vehicles on 2 cores)."""

    def __init__(self, vehicle_ids, *, listen: list[str] | None = None, connect: list[str] | None = None,
                 loss: float = 0.0, seed: int | None = None, silence_timeout: float = 3.0,
                 lockstep: bool = False, routed: bool = False):
        ids = [int(v) for v in vehicle_ids]
        if not ids or len(set(ids)) != len(ids):
            raise ValueError("a site needs distinct vehicle ids")
        self.session = transport.open_session(listen, connect, routed=routed)
        self.bridges: dict[int, Bridge] = {}
        try:
            for vid in ids:
                self.bridges[vid] = Bridge(vid, session=self.session, loss=loss,
                                           seed=None if seed is None else seed + vid,
                                           silence_timeout=silence_timeout, lockstep=lockstep, loop=False)
        except BaseException:
            self._close_bridges()
            self.session.close()
            raise
        self.selector = selectors.DefaultSelector()
        for b in self.bridges.values():
            self.selector.register(b.sock, selectors.EVENT_READ, (b, False))
            self.selector.register(b._wake_r, selectors.EVENT_READ, (b, True))
        self.stop_event = threading.Event()
        self.thread = threading.Thread(target=self._run, name="bridge-site", daemon=True)
        self.thread.start()

    @property
    def udp_ports(self) -> dict[int, int]:
        return {vid: b.udp_port for vid, b in self.bridges.items()}

    def _run(self) -> None:
        """Waits for any vehicle's datagram (or wake-up); the vehicles heard are looked
        after at once, all of them when the earliest of their timers is due."""
        bridges = list(self.bridges.values())
        due = 0.0
        while not self.stop_event.is_set():
            now = time.monotonic()
            if now >= due:
                for b in bridges:
                    b._housekeeping()
                due = now + min(b._poll_timeout() for b in bridges)
            for key, _ in self.selector.select(max(0.0, due - time.monotonic())):
                b, wake = key.data
                if wake:
                    drain_wakeups(b._wake_r)
                else:
                    b._receive()
                b._housekeeping()

    def _close_bridges(self) -> None:
        for b in self.bridges.values():
            b.close()

    def close(self) -> None:
        self.stop_event.set()
        for b in self.bridges.values():
            b._wake()
        self.thread.join(timeout=2)
        self.selector.close()
        self._close_bridges()
        self.session.close()


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", type=int, action="append", required=True,
                   help="vehicle id (MAVLink system id); repeated: one process bridges them all "
                   "(a site: one Zenoh session, one receive loop; UDP only)")
    p.add_argument("--udp-port", type=int, default=0, help="UDP port to bind on 127.0.0.1 (0: free)")
    p.add_argument("--vehicle-port", type=int, help="the vehicle's UDP port (default: learnt from its frames)")
    p.add_argument("--serial", help="serial device of a radio instead of UDP")
    p.add_argument("--baud", type=int, default=57600)
    p.add_argument("--connect", action="append", default=[], help="Zenoh endpoint to connect to")
    p.add_argument("--listen", action="append", default=[], help="Zenoh endpoint to listen on")
    p.add_argument("--loss", type=float, default=0.0, help="fault injection: frame loss probability")
    p.add_argument("--seed", type=int, help="seed of the fault injection")
    p.add_argument("--silence-timeout", type=float, default=3.0,
                   help="seconds without a vehicle frame before the liveliness token goes")
    p.add_argument("--lockstep", action="store_true",
                   help="the vehicle is a lock-step SITL: forward its SIM_CLOCK frames in order, "
                   "never drop them, release held frames at them, no silence timeout")
    p.add_argument("--routed", action="store_true",
                   help="the --connect endpoint is a Zenoh router (gcs router, another host): a client "
                   "of it, on a 1 s lease so that a cut link shows as the vehicle lost")


def run(args) -> int:
    from gcs.errors import InputError

    if not 0.0 <= args.loss < 1.0:
        raise InputError("--loss: must be in [0, 1)")
    if not args.connect and not args.listen:
        raise InputError("--connect/--listen: give at least one Zenoh endpoint")
    if len(args.vehicle) > 1:
        return _run_site(args)
    b = Bridge(args.vehicle[0], udp_port=args.udp_port, vehicle_port=args.vehicle_port,
               serial=args.serial, baud=args.baud, listen=args.listen, connect=args.connect,
               loss=args.loss, seed=args.seed, silence_timeout=args.silence_timeout,
               lockstep=args.lockstep, routed=args.routed)
    print(f"READY udp_port={b.udp_port or 0}", flush=True)
    transport.wait_until_stopped()
    b.close()
    return 0


def _run_site(args) -> int:
    """Several vehicles: a Site. Each vehicle's UDP port is a free one (READY
    udp_ports=ID:PORT,...), learnt from its frames; fault injection seeded with
    --seed + the vehicle id."""
    from gcs.errors import InputError

    if len(set(args.vehicle)) != len(args.vehicle):
        raise InputError("--vehicle: each vehicle once")
    for flag, given in (("--serial", args.serial), ("--udp-port", args.udp_port), ("--vehicle-port", args.vehicle_port)):
        if given:
            raise InputError(f"{flag}: one vehicle only (a site takes free UDP ports, learns the vehicles')")
    site = Site(args.vehicle, listen=args.listen, connect=args.connect, loss=args.loss, seed=args.seed,
                silence_timeout=args.silence_timeout, lockstep=args.lockstep, routed=args.routed)
    print("READY udp_ports=" + ",".join(f"{v}:{p}" for v, p in site.udp_ports.items()), flush=True)
    transport.wait_until_stopped()
    site.close()
    return 0


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gcs.link.bridge", description=__doc__.splitlines()[0])
    add_arguments(p)
    return run(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
