"""A UDP gateway for third-party MAVLink tools (MAVProxy, QGroundControl, MAVSDK):
the ground-side mirror of gcs.link.bridge.

Frames from the vehicles (Zenoh ``fleet/<id>/mav/up``) go, unchanged, as UDP datagrams
to the tool; datagrams from the tool go, unchanged, to the vehicles
(``fleet/<id>/mav/down``), so checksums and signatures hold end to end. With `log`,
every frame of both directions is recorded as a .tlog (gcs.logs.tlog).

    python -m gcs.interop.gateway --listen tcp/127.0.0.1:7447 --vehicle 1 --udp 127.0.0.1:14550
    mavproxy.py --master=udpin:127.0.0.1:14550

The tool's address: frames are sent to `peer` (the tool listening, e.g. MAVProxy's
``udpin:``) and, once the tool has sent something, to the address it sent from.
"""

from __future__ import annotations

import argparse
import select
import socket
import sys
import threading

from gcs.link import transport
from gcs.link.bridge import split_frames
from gcs.logs.tlog import TlogWriter


class UdpGateway:
    def __init__(self, vehicles: list[int] | None = None, *, peer=("127.0.0.1", 14550), bind_port: int = 0,
                 listen: list[str] | None = None, connect: list[str] | None = None, session=None, log=None):
        self.fixed = list(vehicles) if vehicles else None
        self.seen: set[int] = set(self.fixed or [])
        self.peer = tuple(peer) if peer else None
        self.own_session = session is None
        self.session = session or transport.open_session(listen, connect)
        self.log = TlogWriter(log) if log else None
        self.stats = {"up_frames": 0, "down_frames": 0}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", bind_port))
        self.udp_port = self.sock.getsockname()[1]
        self.lock = threading.Lock()
        self.pubs = {}
        keys = [transport.up_key(v) for v in self.fixed] if self.fixed else ["fleet/*/mav/up"]
        self.subs = [self.session.declare_subscriber(k, self._on_up) for k in keys]
        self.stop_event = threading.Event()
        self.thread = threading.Thread(target=self._run, name="udp-gateway", daemon=True)
        self.thread.start()

    def _on_up(self, sample) -> None:
        vid = transport.vehicle_id_of(sample.key_expr)
        data = sample.payload.to_bytes()
        if vid is not None:
            with self.lock:
                self.seen.add(vid)
        if self.log is not None:
            for f in split_frames(data):
                self.log.write(f)
        self.stats["up_frames"] += 1
        if self.peer is not None:
            try:
                self.sock.sendto(data, self.peer)
            except OSError:
                pass

    def _down(self, data: bytes) -> None:
        if self.log is not None:
            for f in split_frames(data):
                self.log.write(f)
        with self.lock:
            targets = sorted(self.seen)
        for vid in targets:
            pub = self.pubs.get(vid)
            if pub is None:
                pub = self.pubs[vid] = self.session.declare_publisher(transport.down_key(vid))
            pub.put(data)
        self.stats["down_frames"] += 1

    def _run(self) -> None:
        while not self.stop_event.is_set():
            r, _, _ = select.select([self.sock], [], [], 0.05)
            if not r:
                continue
            try:
                data, addr = self.sock.recvfrom(65536)
            except OSError:
                continue
            self.peer = addr
            self._down(data)

    def close(self) -> None:
        self.stop_event.set()
        self.thread.join(timeout=2)
        for s in self.subs:
            try:
                s.undeclare()
            except Exception:
                pass
        self.sock.close()
        if self.log is not None:
            self.log.close()
        if self.own_session:
            self.session.close()


def _hostport(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    return host or "127.0.0.1", int(port)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m gcs.interop.gateway", description=__doc__.splitlines()[0],
                                epilog="example: python -m gcs.interop.gateway --listen tcp/127.0.0.1:7447 "
                                "--vehicle 1 --udp 127.0.0.1:14550")
    p.add_argument("--vehicle", type=int, action="append", help="vehicle id (repeat; default: every vehicle heard)")
    p.add_argument("--udp", default="127.0.0.1:14550", help="the tool's UDP address (HOST:PORT)")
    p.add_argument("--bind-port", type=int, default=0, help="local UDP port on 127.0.0.1 (0: free)")
    p.add_argument("--connect", action="append", default=[], help="Zenoh endpoint to connect to")
    p.add_argument("--listen", action="append", default=[], help="Zenoh endpoint to listen on")
    p.add_argument("--log", help="record both directions to this .tlog (must not exist)")
    args = p.parse_args(argv)
    if not args.connect and not args.listen:
        p.error("--connect/--listen: give at least one Zenoh endpoint")
    g = UdpGateway(args.vehicle, peer=_hostport(args.udp), bind_port=args.bind_port,
                   listen=args.listen, connect=args.connect, log=args.log)
    print(f"READY udp_port={g.udp_port}", flush=True)
    transport.wait_until_stopped()
    g.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
