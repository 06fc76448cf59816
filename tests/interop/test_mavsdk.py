"""A third-party MAVLink API, as for a PX4 or ArduPilot vehicle (issue 13): MAVSDK (the
`mavsdk` package, a ctypes binding over its own libcmavsdk: no server process, no
network beyond 127.0.0.1) connects to `gcs sim --mavlink-udp PORT` (the vehicle's
MAVLink through its bridge, Zenoh and gcs.interop.gateway to udp://127.0.0.1:PORT, as
PX4's SITL sends to 14540), reads telemetry and health, arms, takes off and lands with
its generic Action plugin. A relay between the gateway and MAVSDK records what MAVSDK
sends, so the test says which commands the generic path uses and how the vehicle reads
them:

  arm      MAV_CMD_COMPONENT_ARM_DISARM param1 = 1      -> fc_core_arm
  takeoff  MAV_CMD_NAV_TAKEOFF, params 1-6 NaN, param7 = MAVSDK's takeoff altitude
           setting (2 m by default; PX4 reads it as altitude AMSL, here home is at
           altitude 0 so it is the same) -> the core's takeoff to param7 above where
           it stands, capped by the flight volume (NaN param7: the default, 1 m)
  land     MAV_CMD_NAV_LAND                              -> fc_core_land; idle on the floor

Health: gyro, accelerometer, local position (LOCAL_POSITION_NED), home (HOME_POSITION)
and armable (SYS_STATUS pre-arm check) are OK; the magnetometer and the global position
are not, and must not be: a Crazyflie has no magnetometer and no GPS, and the SITL's
SYS_STATUS says so (health_all_ok is therefore False, as for any indoor vehicle)."""

from __future__ import annotations

import os
import select
import socket
import subprocess
import sys
import threading
import time

import pytest

from gcs.link import dialect, transport
from gcs.sitl import REPO

try:
    from mavsdk import ComponentType, Configuration, Mavsdk
    from mavsdk.plugins.action import Action
    from mavsdk.plugins.telemetry import LandedState, Telemetry
except Exception as exc:  # not installed, or its native library does not load here
    pytest.skip(f"mavsdk cannot run here: {exc!r}", allow_module_level=True)

TIMEOUT = 60.0


class Relay(threading.Thread):
    """UDP between the gateway (which sends to this socket) and MAVSDK (listening on
    mavsdk_port); decodes what MAVSDK sends with the project's dialect."""

    def __init__(self, mavsdk_port: int):
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.client = ("127.0.0.1", mavsdk_port)
        self.gateway = None
        self.rx = dialect.new_mavlink()
        self.sent: list = []  # MAVSDK's COMMAND_LONG / COMMAND_INT
        self.running = True
        self.start()

    def run(self) -> None:
        while self.running:
            r, _, _ = select.select([self.sock], [], [], 0.1)
            if not r:
                continue
            data, addr = self.sock.recvfrom(65536)
            if addr == self.client:
                for m in self.rx.parse_buffer(data) or []:
                    if m.get_type() == "COMMAND_LONG":
                        self.sent.append(m)
                if self.gateway is not None:
                    self.sock.sendto(data, self.gateway)
            else:
                self.gateway = addr
                self.sock.sendto(data, self.client)

    def commands(self, command: int) -> list:
        return [m for m in list(self.sent) if m.command == command]

    def close(self) -> None:
        self.running = False
        self.join(2)
        self.sock.close()


def wait_for(cond, what: str, timeout: float = TIMEOUT):
    deadline = time.monotonic() + timeout
    while True:
        v = cond()
        if v:
            return v
        assert time.monotonic() < deadline, f"never came: {what}"
        time.sleep(0.05)  # polls reported state; the outcome is the state


@pytest.fixture
def sim_with_mavsdk():
    mavsdk_port = transport.free_port()
    relay = Relay(mavsdk_port)
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.Popen([sys.executable, "-m", "gcs.cli", "sim", "--vehicles", "1", "--sensors", "mocap",
                             "--crtp-port", str(transport.free_port()), "--zenoh",
                             f"tcp/127.0.0.1:{transport.free_port()}", "--mavlink-udp", str(relay.port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    m = None
    try:
        m = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        m.add_any_connection(f"udpin://127.0.0.1:{mavsdk_port}")
        system = m.first_autopilot(TIMEOUT)
        assert system is not None, "MAVSDK found no autopilot"
        yield system, relay
    finally:
        proc.terminate()
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
        relay.close()
        if m is not None:
            m.destroy()


def test_mavsdk_reads_health_arms_takes_off_and_lands(sim_with_mavsdk):
    system, relay = sim_with_mavsdk
    d = dialect.load()
    t, a = Telemetry(system), Action(system)
    h = wait_for(lambda: (lambda h: h if h.is_home_position_ok and h.is_armable else None)(t.health()),
                 "home position and armable")
    print(f"\nMAVSDK health: {vars(h)}; health_all_ok {t.health_all_ok()}")
    assert h.is_gyrometer_calibration_ok and h.is_accelerometer_calibration_ok and h.is_local_position_ok
    assert not h.is_magnetometer_calibration_ok and not h.is_global_position_ok  # none on board: told so
    assert not t.health_all_ok()
    pos = t.position_velocity_ned().position
    assert abs(pos.north_m) < 0.1 and abs(pos.east_m) < 0.1 and abs(pos.down_m) < 0.1  # home (0, 0, 0)
    q = t.attitude_quaternion()
    assert abs(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z - 1.0) < 1e-3
    assert 3.0 < t.battery().voltage_v < 4.3
    assert t.landed_state() == LandedState.ON_GROUND and not t.armed()

    a.arm()
    wait_for(t.armed, "armed")
    (arm,) = relay.commands(d.MAV_CMD_COMPONENT_ARM_DISARM)[:1]
    assert arm.param1 == 1.0
    a.takeoff()
    wait_for(lambda: t.landed_state() == LandedState.IN_AIR, "in the air (EXTENDED_SYS_STATE)")
    (take,) = relay.commands(d.MAV_CMD_NAV_TAKEOFF)[:1]
    print(f"MAVSDK takeoff: MAV_CMD_NAV_TAKEOFF params {[take.param1, take.param2, take.param3, take.param4, take.param5, take.param6, take.param7]}, "
          f"takeoff altitude setting {a.get_takeoff_altitude()} m")
    up = wait_for(lambda: (lambda p: p if p.down_m < -0.5 else None)(t.position_velocity_ned().position), "climbed")
    print(f"climbed to {-up.down_m:.2f} m")
    a.land()
    wait_for(lambda: t.landed_state() == LandedState.ON_GROUND and not t.armed(), "landed and disarmed")
    assert relay.commands(d.MAV_CMD_NAV_LAND)
    assert abs(t.position_velocity_ned().position.down_m) < 0.1
