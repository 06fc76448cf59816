"""A third-party MAVLink peer: MAVProxy (installed without its GUI dependencies:
`pip install --no-deps MAVProxy pyserial`) connects to a SITL vehicle through the
link (SITL -> UDP -> gcs.link.bridge -> Zenoh -> gcs.interop.gateway -> UDP ->
MAVProxy), sees its heartbeat and position, and gets a COMMAND_ACK for an arm command.
The gateway records the session as a .tlog; every frame of it, and of MAVProxy's own
tlog, decodes with pymavlink and the project's dialect. Vehicle parameter set:
crazyflie2 (the SITL default)."""

import os
import re
import select
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from gcs.link import transport
from gcs.logs import tlog


MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) or shutil.which("mavproxy.py")
HOME = (1.5, -0.5, 0.0)  # ENU; ODOMETRY (NED) reports north = -0.5, east = 1.5


class _Reader(threading.Thread):
    def __init__(self, proc):
        super().__init__(daemon=True)
        self.proc, self.text, self.lock = proc, "", threading.Lock()
        self.start()

    def run(self):
        fd = self.proc.stdout.fileno()
        while True:
            r, _, _ = select.select([fd], [], [], 0.2)
            if r:
                chunk = os.read(fd, 65536)
                if not chunk:
                    return
                with self.lock:
                    self.text += chunk.decode(errors="replace")
            elif self.proc.poll() is not None:
                return

    def wait_for(self, pattern, timeout, start=0):
        deadline = time.monotonic() + timeout
        rx = re.compile(pattern)
        while time.monotonic() < deadline:
            with self.lock:
                m = rx.search(self.text, start)
            if m:
                return m
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        with self.lock:
            tail = self.text[-3000:]
        pytest.fail(f"MAVProxy never printed {pattern!r}; its output ends with:\n{tail}")

    def mark(self):
        with self.lock:
            return len(self.text)


def _ask(mp, out, cmd, pattern, timeout=10):
    """Types cmd into MAVProxy and waits for pattern in what it prints after."""
    start = out.mark()
    mp.stdin.write((cmd + "\n").encode())
    mp.stdin.flush()
    return out.wait_for(pattern, timeout, start)


def _mavproxy_sees_the_vehicle(mp, out):
    """MAVProxy's view of the vehicle: its heartbeat, its position, the ACK of an arm."""
    out.wait_for(r"Detected vehicle 1:1", 30)  # MAVProxy saw the heartbeat
    m = _ask(mp, out, "status HEARTBEAT", r"HEARTBEAT \{type : (\d+), autopilot : (\d+)")
    assert int(m.group(1)) == 2  # MAV_TYPE_QUADROTOR
    m = _ask(mp, out, "status ODOMETRY", r"ODOMETRY \{[^}]*?x : ([-\d.e]+), y : ([-\d.e]+), z : ([-\d.e]+)")
    north, east, down = (float(g) for g in m.groups())
    assert abs(north - HOME[1]) < 0.05 and abs(east - HOME[0]) < 0.05 and abs(down) < 0.05
    _ask(mp, out, "arm throttle", r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED", timeout=15)


def _session(tmp_path, gw_log):
    """A SITL vehicle behind the gateway with MAVProxy as its peer, checked from
    MAVProxy's side; everything stopped on return (the gateway's log is then closed)."""
    from gcs.interop.gateway import UdpGateway
    from gcs.sitl import Simulation

    mp_port = transport.free_port()
    sim = Simulation(1, lockstep=False, homes=[HOME])
    gw = UdpGateway([1], peer=("127.0.0.1", mp_port), listen=[sim.endpoint], log=gw_log)
    mp = None
    try:
        sim.start()
        mp = subprocess.Popen(
            [sys.executable, MAVPROXY, f"--master=udpin:127.0.0.1:{mp_port}", f"--state-basedir={tmp_path}",
             f"--logfile={tmp_path / 'mavproxy.tlog'}"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, cwd=tmp_path,
        )
        _mavproxy_sees_the_vehicle(mp, _Reader(mp))
    finally:
        if mp is not None:
            try:
                mp.stdin.close()  # end of input: MAVProxy exits
                mp.wait(timeout=10)
            except Exception:
                mp.kill()
                mp.wait(timeout=5)
        gw.close()
        sim.stop()


def _check_gateway_log(gw_log):
    """The gateway's log: both directions. Every frame decodes with the project dialect,
    except requests of MAVProxy's (e.g. REQUEST_DATA_STREAM) that the reduced Python
    dialect (firmware/mavlink/generate.py) does not carry: those are checked, CRC and
    all, with pymavlink's full common dialect and must come from MAVProxy (255)."""
    from pymavlink.dialects.v20 import common

    full = common.MAVLink(None)
    st = tlog.Stats()
    seen = set()
    unknown_from_mavproxy = 0
    for rec, msg in tlog.decode(gw_log, stats=st):
        assert msg is not None
        if msg.__class__.__name__ == "MAVLink_unknown":
            other = full.decode(bytearray(rec.frame))
            assert other.get_srcSystem() == 255, other
            unknown_from_mavproxy += 1
            continue
        seen.add((msg.get_srcSystem(), msg.get_srcComponent(), msg.get_type()))
        if msg.get_type() == "COMMAND_ACK" and msg.command == 400:
            assert msg.result == 0  # MAV_RESULT_ACCEPTED
    assert st.records > 50 and st.bad_crc == 0 and st.decoded + st.unknown == st.records
    assert st.unknown == unknown_from_mavproxy
    assert {(1, 1, "HEARTBEAT"), (1, 1, "ODOMETRY"), (1, 25, "ODOMETRY"), (1, 1, "POSITION_TARGET_LOCAL_NED"),
            (1, 1, "COMMAND_ACK")} <= seen
    mavproxy_ids = {(s, c) for s, c, t in seen if t == "COMMAND_LONG"}
    assert mavproxy_ids and all(s == 255 for s, c in mavproxy_ids)  # MAVProxy's arm command went down


def _check_mcap_export(gw_log, tmp_path):
    """A real session's log exports to MCAP: the truth pose is the vehicle's home (ENU)."""
    import json

    from mcap.reader import make_reader

    from gcs.logs.mcap_export import export

    doc = export(gw_log, tmp_path / "session.mcap", progress=False)
    assert doc["topics"]["/vehicle1/truth"] > 0 and doc["topics"]["/tf"] > 0
    with open(tmp_path / "session.mcap", "rb") as f:
        poses = [json.loads(m.data) for _, c, m in make_reader(f).iter_messages(topics=["/vehicle1/truth"])]
    p = poses[0]["pose"]["position"]
    assert abs(p["x"] - HOME[0]) < 0.05 and abs(p["y"] - HOME[1]) < 0.05 and abs(p["z"] - HOME[2]) < 0.05


def test_mavproxy_sees_heartbeat_position_and_acks_arm(tmp_path):
    if MAVPROXY is None:
        pytest.skip("MAVProxy is not installed (pip install --no-deps MAVProxy pyserial)")
    from gcs.sitl import sitl_binary

    try:
        sitl_binary()
    except Exception as exc:
        pytest.skip(str(exc))

    gw_log = tmp_path / "gateway.tlog"
    _session(tmp_path, gw_log)
    _check_gateway_log(gw_log)

    # and MAVProxy's own tlog is read by ours
    st2 = tlog.Stats()
    types = {msg.get_type() for _, msg in tlog.decode(tmp_path / "mavproxy.tlog", stats=st2) if msg is not None}
    assert st2.records > 0 and st2.bad_crc == 0 and {"HEARTBEAT", "ODOMETRY"} <= types

    _check_mcap_export(gw_log, tmp_path)
