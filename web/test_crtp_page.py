"""The page flies a vehicle spoken to over CRTP (issue 13): a SITL vehicle answering
only CRTP on udp:// (its MAVLink goes to a sink), `gcs serve --vehicles 0 --crazyflie
udp://...` (a CRTP bridge joins it to the fleet); the Fleet tab says what it is, uploads
the figure eight through its trajectory memory, starts it, it flies and lands, and the
flight log is written."""

import re
import shutil
import socket

import pytest

from browser_helpers import upload_start_until_landed

from gcs.sitl import REPO

pytest.importorskip("cflib")
pytestmark = pytest.mark.browser


@pytest.fixture
def crtp_vehicle():
    from gcs.sitl import SitlProcess

    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    sitl = SitlProcess(1, sink.getsockname()[1], crtp_port=0, home=(0.0, 0.0, 0.0), clock_offset_us=5_000_000)
    try:
        yield sitl
    finally:
        sitl.stop()
        sink.close()


def test_the_page_flies_a_crtp_vehicle(serve, page, tmp_path, crtp_vehicle):
    missions = tmp_path / "missions"
    missions.mkdir()
    shutil.copy(REPO / "missions" / "demo.json", missions / "demo.json")
    uri = f"udp://127.0.0.1:{crtp_vehicle.crtp_port}"
    url = serve("--mission", str(missions / "demo.json"), "--missions-dir", str(missions), "--logs",
                str(tmp_path / "logs"), "--vehicles", "0", "--crazyflie", uri, "--trajectory", str(REPO / "missions" / "figure8.csv"))
    page.goto(url)
    page.get_by_text("Connected").first.wait_for(timeout=180_000)  # viser's client on a busy machine
    page.get_by_role("tab", name="Fleet").click()
    page.get_by_text(re.compile(r"Vehicle 1: idle")).first.wait_for(timeout=60_000)
    page.get_by_text("CRTP, our flight core").first.wait_for(timeout=60_000)  # the kind, from AUTOPILOT_VERSION
    upload_start_until_landed(page, tmp_path / "logs", "crtp")
    modes = [m["mode"] for m in crtp_vehicle.modes()]
    assert "follow" in modes and modes[-1] == "idle"  # the vehicle itself followed and is down
