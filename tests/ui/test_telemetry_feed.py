"""The page's telemetry consumer as `gcs bench fleet` runs it (python -m
gcs.ui.telemetry_feed): a process of its own on a client session, every estimate frame
of the window into its state (by time_usec), the truth apart, draws counted."""

import json
import os
import subprocess
import sys
import time

import pytest

from gcs.link import transport
from gcs.sitl import REPO, _read_ready
from tests.ui.test_fleet_panel import VID, PlayedVehicle

WAIT_S = 120.0  # bounds that only decide a failure (a busy machine)


def _count(proc) -> tuple[int, int]:
    """(estimate frames the consumer took, the latest one's time_usec)."""
    proc.stdin.write(b"count\n")
    proc.stdin.flush()
    line = "\n"
    while line == "\n":  # the READY line's end may come after the READY read
        line = proc.stdout.readline().decode()
    assert line.startswith("COUNT "), line
    return int(line.split()[1]), int(line.split()[2])


def test_the_consumer_process_takes_every_frame_of_the_window(tmp_path):
    endpoint = f"tcp/127.0.0.1:{transport.free_port()}"
    listener = transport.open_session(listen=[endpoint])  # the router's place: a peer the client reaches
    vehicle = PlayedVehicle(endpoint)
    out = tmp_path / "page.json"
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "gcs.ui.telemetry_feed", "--connect", endpoint, "--ids", str(VID),
                             "--out", str(out)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env=env, bufsize=0)
    try:
        assert _read_ready(proc, "telemetry feed", timeout=WAIT_S)["_rest"] == b""
        # frames until the consumer's subscription is known to the sender (it has one)
        t_us, deadline = 1_000_000, time.monotonic() + WAIT_S
        warm = []
        while _count(proc)[0] == 0:
            if time.monotonic() > deadline:
                pytest.fail("no frame reached the consumer")
            vehicle.odometry(t_us, (0.0, 0.0, 1.0))
            warm.append(t_us)
            t_us += 20_000
        proc.stdin.write(b"start\n")
        sent = []
        for k in range(200):
            t = t_us + 20_000 * (k + 1)
            vehicle.odometry(t, (0.01 * k, 0.0, 1.0))
            vehicle.odometry(t, (0.01 * k, 0.0, 1.0), truth=True)
            sent.append(t)
        deadline = time.monotonic() + WAIT_S
        while _count(proc)[1] < sent[-1] and time.monotonic() < deadline:
            pass  # each count is a round trip to the consumer; one sender's frames come in order
        proc.stdin.write(b"end\n")
        proc.stdin.close()
        assert proc.wait(WAIT_S) == 0, proc.stderr.read().decode()[-2000:]
        doc = json.loads(out.read_text())
        missing = sorted(set(sent) - set(doc["stamps"][str(VID)]))
        assert not missing, f"{len(missing)} of {len(sent)} frames never reached the page's state"
        assert set(doc["stamps"][str(VID)]) <= set(warm) | set(sent)
        assert 1 <= doc["drawn"][str(VID)] <= len(sent) and doc["draw_step_cpu_ms"] > 0
    finally:
        if proc.poll() is None:
            proc.kill()
        vehicle.close()
        listener.close()
