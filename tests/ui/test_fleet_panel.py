"""The Fleet tab without a browser (issue 14): a real viser server and a real fleet on a
loopback Zenoh session; the far end is this test playing a vehicle (a liveliness token
and MAVLink 2 frames on fleet/<id>/mav/up, as the SITL's bridge sends them). The panel
shows the battery, says when the vehicle lands for low battery (row and notification),
takes every ODOMETRY frame into its state, and scales the position-error axis."""


import numpy as np
import pytest

from tests.ui.waits import until

from gcs.link import dialect, transport
from gcs.ui.fleet_panel import error_axis_top, is_low_battery

VID = 7
WAIT_S = 60.0  # bounds that only decide a failure (a busy machine)


def _until(cond, what: str, timeout: float = WAIT_S):
    until(cond, what, timeout, 0.02)


class PlayedVehicle:
    """Frames a vehicle sends, over a Zenoh session of its own connected to the fleet's."""

    def __init__(self, endpoint: str):
        self.session = transport.open_session(connect=[endpoint])
        self.pub = transport.declare_link_publisher(self.session, transport.up_key(VID))
        self.mav = dialect.new_mavlink(VID, dialect.AUTOPILOT_COMPID)
        self.truth_mav = dialect.new_mavlink(VID, dialect.TRUTH_COMPID)
        self.token = self.session.liveliness().declare_token(transport.liveliness_key(VID))

    def send(self, msg, mav=None) -> None:
        mav = mav or self.mav
        self.pub.put(bytes(msg.pack(mav)))
        mav.seq = (mav.seq + 1) % 256

    def heartbeat(self, mode: str) -> None:
        d = dialect.load()
        custom = dialect.MODES.index(mode)
        self.send(d.MAVLink_heartbeat_message(d.MAV_TYPE_QUADROTOR, d.MAV_AUTOPILOT_GENERIC, 0, custom, 0, 3))

    def battery(self, volts: float, percent: int) -> None:
        d = dialect.load()
        self.send(d.MAVLink_sys_status_message(0, 0, 0, 500, int(volts * 1000), -1, percent, 0, 0, 0, 0, 0, 0))

    def statustext(self, severity: int, text: str) -> None:
        d = dialect.load()
        self.send(d.MAVLink_statustext_message(severity, text.encode()))

    def odometry(self, t_us: int, pos, truth: bool = False) -> None:
        d = dialect.load()
        n, e, down = pos[1], pos[0], -pos[2]  # ENU -> NED
        m = d.MAVLink_odometry_message(t_us, 1, 2, n, e, down, [1, 0, 0, 0], 0, 0, 0, 0, 0, 0,
                                       [0.0004] + [0.0] * 5 + [0.0004] + [0.0] * 4 + [0.0004] + [0.0] * 9,
                                       [float("nan")] * 21, 0, 0, 100)
        self.send(m, self.truth_mav if truth else None)

    def close(self) -> None:
        self.token.undeclare()
        self.session.close()


@pytest.fixture
def panel_and_vehicle():
    import viser

    from gcs.clocks import WallClock
    from gcs.fleet import Fleet
    from gcs.ui.fleet_panel import FleetPanel

    endpoint = f"tcp/127.0.0.1:{transport.free_port()}"
    fleet = Fleet(listen=[endpoint])
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    panel = FleetPanel(server, fleet, None, {VID: np.zeros(3)}, WallClock())
    vehicle = PlayedVehicle(endpoint)
    try:
        _until(lambda: VID in panel.rows, "the panel has a row for the vehicle")
        yield panel, vehicle
    finally:
        panel.close()
        vehicle.close()
        fleet.close()
        server.stop()


def test_low_battery_landing_shows_in_the_row_and_as_a_notification(panel_and_vehicle):
    panel, vehicle = panel_and_vehicle
    d = dialect.load()
    vehicle.heartbeat("follow")
    vehicle.battery(3.71, 42)
    row = panel.rows[VID]
    _until(lambda: "3.71 V (42 %)" in row.status.content and f"Vehicle {VID}: flying" in row.status.content,
           "battery and state in the row")
    assert "low battery" not in row.status.content and not any("low battery" in t for t, _ in panel.notices)
    # a warning of another kind, and an INFO that mentions the battery, are not a low-battery landing
    vehicle.statustext(d.MAV_SEVERITY_WARNING, "takeoff: no live position aiding")
    vehicle.statustext(d.MAV_SEVERITY_INFO, "low battery check passed")
    vehicle.battery(3.28, 6)
    vehicle.statustext(d.MAV_SEVERITY_WARNING, "low battery 3.28 V: landing")
    vehicle.heartbeat("landing")
    _until(lambda: f"Vehicle {VID}: landing (low battery)" in row.status.content, "landing (low battery) in the row")
    assert "3.28 V (6 %): low battery 3.28 V: landing" in row.status.content
    titles = [t for t, _ in panel.notices]
    assert titles.count(f"Vehicle {VID}: low battery") == 1  # the INFO did not count
    body = dict(panel.notices)[f"Vehicle {VID}: low battery"]
    assert "lands at 3.28 V (6 %)" in body and "low battery 3.28 V: landing" in body


def test_every_odometry_frame_reaches_the_page_state_and_draws_follow_at_their_rate(panel_and_vehicle):
    panel, vehicle = panel_and_vehicle
    feed = panel.feed.feeds[VID]
    r0 = feed.received
    frames = 300
    for k in range(frames):
        vehicle.odometry(1_000_000 + 20_000 * k, (0.01 * k, 0.5, 1.0))
        vehicle.odometry(1_000_000 + 20_000 * k, (0.01 * k, 0.5, 1.0), truth=True)
    _until(lambda: feed.received - r0 >= frames, f"{frames} estimate frames received")
    assert feed.received - r0 == frames and feed.truth_received >= frames  # the truth apart
    _until(lambda: np.allclose(panel.rows[VID].view.estimate.position, (0.01 * (frames - 1), 0.5, 1.0)),
           "the marker drawn at the last estimate")
    # sent faster than the panel draws: every frame received, fewer draws than frames
    assert 1 <= feed.drawn <= feed.received
    view = panel.rows[VID].view
    assert view.ellipsoid.visible and np.allclose(view.ellipsoid.scale, 2 * 0.02, atol=1e-6)  # 2 sigma of var 4e-4


def test_low_battery_text_and_the_error_axis():
    d = dialect.load()
    warn = d.MAVLink_statustext_message(d.MAV_SEVERITY_WARNING, b"Low battery: 3.2 V, landing")
    assert is_low_battery(warn)
    assert not is_low_battery(d.MAVLink_statustext_message(d.MAV_SEVERITY_NOTICE, b"low battery"))
    assert not is_low_battery(d.MAVLink_statustext_message(d.MAV_SEVERITY_CRITICAL, b"battery low"))
    # centimetre errors on a centimetre axis (not uPlot's 0..100 of all-zero data)
    assert error_axis_top([0.0, 0.0]) == 0.05
    assert error_axis_top([0.0, 0.012, 0.031]) == 0.05
    assert error_axis_top([0.07]) == 0.1 and error_axis_top([0.3]) == 0.5 and error_axis_top([12.0]) == 20.0
    assert error_axis_top([0.02], current=1.0) == 0.05  # shrinks when the data fall under 30 %
    assert error_axis_top([0.5], current=1.0) == 1.0  # kept while they fill it
    assert error_axis_top([1.1], current=1.0) == 2.0
