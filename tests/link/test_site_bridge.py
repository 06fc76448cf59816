"""A site's bridge (gcs.link.bridge.Site, `python -m gcs.link.bridge --vehicle 1
--vehicle 2 ...`): the links of several vehicles in one process, one Zenoh session and
one receive loop, behaving as that many per-vehicle bridges. Real SITL processes,
bridge processes and Zenoh (gcs.sitl.Simulation(bridge="site"))."""

import subprocess
import sys
import time

import pytest

from gcs.fleet import Fleet
from gcs.flight import fly
from gcs.sitl import REPO, Simulation
from tests.test_lockstep_determinism import hop  # the determinism tests' flight

pytestmark = pytest.mark.timeout(300)


def test_a_site_flies_the_same_lockstep_flight_log_as_a_bridge_per_vehicle(tmp_path):
    """Lock-step with 30 % frame loss, three vehicles: every frame both ways, its loss,
    duplication and reordering (seeded per vehicle), its order and simulated instant
    are the same whether each vehicle has its own bridge process or all share one."""
    runs = {b: fly(hop(), vehicles=3, lockstep=True, seed=3, loss=0.3, bridge=b,
                   log=str(tmp_path / f"{b}.tlog")) for b in ("vehicle", "site")}
    a, b = runs["vehicle"], runs["site"]
    assert a["log_sha256"] == b["log_sha256"]
    for vid in ("1", "2", "3"):
        assert a["vehicles"][vid]["link"]["lost"] == b["vehicles"][vid]["link"]["lost"] > 0
        assert b["vehicles"][vid]["final_mode"] == "idle" and b["vehicles"][vid]["home_error_m"] < 0.15


def test_a_site_of_one_vehicle_flies():
    """`gcs serve --vehicles 1` asks for a site of one vehicle (the plain bridge, whose
    READY line names one port)."""
    r = fly(hop(), vehicles=1, lockstep=True, seed=3, bridge="site")
    assert r["vehicles"]["1"]["final_mode"] == "idle" and r["vehicles"]["1"]["home_error_m"] < 0.15


def test_a_cut_through_a_site_cuts_that_vehicle_only():
    """Lock-step: vehicle 2's link cut in flight (its bridge in the site drops all but
    the clock, its liveliness token goes); the fleet reports it lost, it hovers and
    lands on its failsafe, vehicle 1 (same process) lands on command."""
    r = fly(hop(), vehicles=2, lockstep=True, seed=2, bridge="site", cut_link_at_s=1.0, cut_vehicle=2)
    assert r["fleet_reported_loss"] is True
    after = [m for m in r["cut_vehicle_console"] if m["t_us"] >= r["vehicles"]["2"]["start_us"]]
    names = [m["mode"] for m in after]
    j = names.index("landing")  # on its own: the link-loss failsafe lands it
    assert after[j]["link_lost"] == 2 and names[-1] == "idle" and after[-1]["z"] < 0.05
    assert r["vehicles"]["2"]["failsafe_events"] > 0
    assert r["vehicles"]["1"]["final_mode"] == "idle" and r["vehicles"]["1"]["failsafe_events"] == 0


def _rx(fleet, ids):
    return {v: fleet.vehicle(v).frames_rx for v in ids}


def _wait(pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.05)
    return False


def test_a_silent_vehicle_of_a_site_is_lost_alone():
    """Wall clock: three vehicles through one bridge process; vehicle 2's SITL stops:
    after the silence timeout its token goes, the others stay reachable and heard."""
    sim = Simulation(3, lockstep=False, seed=7, bridge="site")
    fleet = Fleet(listen=[sim.endpoint])
    try:
        sim.start()
        assert len({b.proc.pid for b in sim.bridges}) == 1
        sim.attach(fleet, timeout=60)
        assert _wait(lambda: all(n > 20 for n in _rx(fleet, sim.ids).values()), 30)
        sim.sitls[1].stop()
        assert fleet.wait_lost(2, timeout=15)
        before = _rx(fleet, [1, 3])
        assert _wait(lambda: all(n > before[v] + 20 for v, n in _rx(fleet, [1, 3]).items()), 30)
        assert fleet.reachable() == [1, 3]
        with pytest.raises(RuntimeError, match="shared with other vehicles"):
            sim.bridges[0].kill()
    finally:
        fleet.close()
        sim.stop()


def test_site_command_line_refuses_what_a_site_cannot_do():
    base = [sys.executable, "-m", "gcs.cli", "bridge", "--vehicle", "1", "--vehicle", "2",
            "--connect", "tcp/127.0.0.1:9"]
    for extra, flag in ((["--udp-port", "14550"], "--udp-port"), (["--serial", "/dev/null"], "--serial"),
                        (["--vehicle", "1"], "--vehicle")):
        r = subprocess.run(base + extra, capture_output=True, text=True, cwd=REPO, timeout=60)
        assert r.returncode == 2 and flag in r.stderr, r.stderr
