"""`gcs sim --vehicles N --crtp-port P`: vehicle i answers CRTP on udp://127.0.0.1:(P+i-1)
(cflib's scan probe, a null packet, gets one back) until SIGTERM, which stops every
vehicle and bridge and exits 0."""

from __future__ import annotations

import os
import select
import signal
import socket
import subprocess
import sys

from gcs.link import transport
from gcs.sitl import REPO


def free_udp_pair() -> int:
    for _ in range(50):
        a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        a.bind(("127.0.0.1", 0))
        p = a.getsockname()[1]
        b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if p < 65535:
                b.bind(("127.0.0.1", p + 1))
                return p
        except OSError:
            pass
        finally:
            a.close()
            b.close()
    raise RuntimeError("no two adjacent free UDP ports")


def test_gcs_sim_answers_crtp_per_vehicle_until_sigterm():
    port = free_udp_pair()
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "gcs.cli", "sim", "--vehicles", "2", "--crtp-port", str(port),
                             "--zenoh", f"tcp/127.0.0.1:{transport.free_port()}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        text = ""
        while "running" not in text:
            r, _, _ = select.select([proc.stdout], [], [], 30.0)
            chunk = os.read(proc.stdout.fileno(), 4096).decode() if r else ""
            assert chunk, f"gcs sim did not start: {text} {proc.stderr.read().decode() if proc.poll() is not None else ''}"
            text += chunk
        lines = text.splitlines()
        assert f"udp://127.0.0.1:{port} (CRTP)" in lines[0] and f"udp://127.0.0.1:{port + 1} (CRTP)" in lines[1]
        for p in (port, port + 1):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.settimeout(5.0)
            s.connect(("127.0.0.1", p))
            s.send(b"\xff")  # cflib's scan probe
            assert s.recv(64) == b"\xff"
            s.close()
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(20) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
    out = subprocess.run(["pgrep", "-f", f"--crtp-port {port}"], capture_output=True, text=True)
    assert out.stdout.strip() == ""  # no vehicle left behind


def test_gcs_sim_refuses_bad_input():
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "sim", "--vehicles", "0"], capture_output=True, text=True)
    assert r.returncode == 2 and "--vehicles" in r.stderr
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "sim", "--zenoh", "tcp/10.0.0.1:7447"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "loopback" in r.stderr


def test_gcs_sim_refuses_bad_mavlink_udp_ports():
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "sim", "--mavlink-udp", "80"], capture_output=True, text=True)
    assert r.returncode == 2 and "--mavlink-udp" in r.stderr and "1024..65535" in r.stderr
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "sim", "--mavlink-udp", "14540", "--mavlink-udp", "14540"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "each once" in r.stderr
