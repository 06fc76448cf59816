"""CRTP vehicles in the fleet like MAVLink ones (issue 13): `gcs fly --crazyflie URI`
flies SITL vehicles answering only CRTP (their MAVLink goes to a sink) through one
CRTP bridge per URI; two of them are started by one broadcast high-level START
(Crazyswarm2's way; over udp:// the same datagram to each vehicle's socket back to
back), and the skew the ground measures (each vehicle's fc.trajStartUs through its
TIMESYNC offset) is compared with the exact one (the SITL's clock is CLOCK_MONOTONIC
plus a known offset). The flight log holds the MAVLink frames the bridges map the log
blocks to and exports to MCAP; a trajectory longer than the vehicle's memory is
refused naming the capacity the vehicle reported. Real processes on 127.0.0.1."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cflib")

from gcs.sitl import REPO, SitlProcess  # noqa: E402

FIG8 = REPO / "missions" / "figure8.csv"


@pytest.fixture
def crtp_sitls(request):
    """n SITL vehicles 1 m apart on x answering CRTP (MAVLink into a sink)."""
    n = getattr(request, "param", 2)
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    sitls = []
    try:
        for i in range(n):
            sitls.append(SitlProcess(i + 1, sink.getsockname()[1], crtp_port=0, home=(float(i), 0.0, 0.0),
                                     clock_offset_us=3_000_000 + 4_567_891 * i, seed=10 + i))
        yield sitls
    finally:
        for s in sitls:
            s.stop()
        sink.close()


def uri(s) -> str:
    return f"udp://127.0.0.1:{s.crtp_port}"


def test_two_crtp_vehicles_fly_and_start_by_one_broadcast(crtp_sitls, tmp_path):
    from gcs.crtp_flight import fly_crazyflies
    from gcs.logs.mcap_export import export

    log = tmp_path / "swarm.tlog"
    r = fly_crazyflies(str(FIG8), [uri(s) for s in crtp_sitls], log=str(log))
    assert r["start"] == "broadcast"
    exact = [s.vehicle_to_monotonic_us(r["vehicles"][str(i + 1)]["started_us"]) for i, s in enumerate(crtp_sitls)]
    exact_skew_ms = (max(exact) - min(exact)) / 1e3
    print(f"\nbroadcast start of 2 CRTP vehicles: skew {exact_skew_ms:.3f} ms exact (SITL clocks), "
          f"{r['start_skew_ms']:.3f} ms as the ground measured it (TIMESYNC through the bridges); datagrams "
          f"{r['broadcast_spread_us']} us apart")
    for vid, v in r["vehicles"].items():
        print(f"vehicle {vid}: connect {v['connect_ms']:.0f} ms, capacity {v['capacity']}, upload "
              f"{v['upload_pieces']} pieces in {v['upload_ms']:.0f} ms, tracking RMSE "
              f"{v['tracking_rmse_m'] * 100:.2f} cm ({v['samples']} samples), landed {v['home_error_m']:.3f} m from home")
        assert v["capacity"] == 64  # what the vehicle's memory info says, asked through the bridge
        assert v["final_mode"] == "idle" and v["home_error_m"] < 0.1
        assert v["samples"] > 50 and v["tracking_rmse_m"] < 0.05
    # both started from the one broadcast: each vehicle logged its own start, and no
    # bridge scheduled a START of its own (that path says start_us= on the console)
    texts = _statustexts(log)
    assert not any(t.startswith("start_us=") for _, t in texts)
    assert {sid for sid, t in texts if t.startswith("group start armed")} == {1, 2}
    # the ground's figure is the exact one up to its clock mapping (TIMESYNC and the
    # bridges' log-clock estimate): a loose bound, the numbers are printed above
    assert abs(r["start_skew_ms"] - exact_skew_ms) < 20.0
    doc = export(log, tmp_path / "swarm.mcap", progress=False)
    for vid in (1, 2):  # the CRTP vehicles' pose and setpoint as for a MAVLink vehicle
        assert doc["topics"][f"/vehicle{vid}/estimate"] > 300 and doc["topics"][f"/vehicle{vid}/setpoint"] > 60
        assert doc["topics"][f"/mavlink/{vid}/1/ODOMETRY"] == doc["topics"][f"/vehicle{vid}/estimate"]


def _statustexts(path):
    from gcs.logs.tlog import decode

    out = []
    for _, m in decode(path):
        if m is not None and m.get_type() == "STATUSTEXT":
            t = m.text if isinstance(m.text, str) else m.text.decode(errors="replace")
            out.append((m.get_srcSystem(), t.rstrip("\0")))
    return out


@pytest.mark.parametrize("crtp_sitls", [1], indirect=True)
def test_gcs_fly_refuses_a_trajectory_longer_than_the_vehicle_memory(crtp_sitls, tmp_path):
    """`gcs fly LONG.csv --crazyflie URI`: exit 2, naming the vehicle, its URI, the pieces
    and the capacity the vehicle reported; nothing was uploaded or flown."""
    from gcs.trajectory import from_function, write_csv

    def circle(t):
        w = 2 * np.pi / 20.0
        out = np.zeros((5, 4))
        for k in range(5):
            out[k, 0] = 0.5 * w ** k * np.cos(w * t + k * np.pi / 2)
            out[k, 1] = 0.5 * w ** k * np.sin(w * t + k * np.pi / 2)
        out[0, 2] = 1.0
        return out

    long_csv = tmp_path / "long.csv"
    write_csv(long_csv, from_function(circle, np.linspace(0.0, 20.0, 71)))
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "fly", str(long_csv), "--crazyflie", uri(crtp_sitls[0]),
                        "--log", str(tmp_path / "refused.tlog")], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 2, r.stderr[-2000:]
    assert "vehicle 1" in r.stderr and uri(crtp_sitls[0]) in r.stderr
    assert "holds 64" in r.stderr and "pieces" in r.stderr
    assert not any(line.startswith("MODE armed") for line in crtp_sitls[0].console.snapshot())


@pytest.mark.parametrize("crtp_sitls", [1], indirect=True)
def test_gcs_fly_crazyflie_cli(crtp_sitls, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "fly", str(FIG8), "--crazyflie", uri(crtp_sitls[0]),
                        "--log", str(tmp_path / "one.tlog")], capture_output=True, text=True, env=env, timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    print(r.stdout)
    assert f"vehicle 1 ({uri(crtp_sitls[0])})" in r.stdout and "start: sync START" in r.stdout
    assert Path(tmp_path / "one.tlog").stat().st_size > 10000


def test_a_mavlink_vehicle_answers_capacity_and_kind():
    """The SITL's MAVLink face answers the same questions as a CRTP bridge: its
    trajectory capacity (PARAM TRAJ_CAPACITY) and what it is (AUTOPILOT_VERSION)."""
    from gcs.crtp_flight import query_capacity
    from gcs.fleet import Fleet
    from gcs.sitl import Simulation
    from gcs.ui.fleet_panel import kind_in_words

    with Simulation(1, lockstep=False) as sim:
        fleet = Fleet(listen=[sim.endpoint])
        try:
            fleet.wait_for([1], timeout=30.0)
            v = fleet.vehicle(1)
            assert query_capacity(v) == 64
            d = v.dialect
            with v.subscribe({"AUTOPILOT_VERSION"}) as q:
                assert v.command(d.MAV_CMD_REQUEST_MESSAGE, (148,)) == d.MAV_RESULT_ACCEPTED
                m = q.get(timeout=5.0)
            assert m is not None and kind_in_words(m.flight_custom_version) == "MAVLink SITL"
            assert m.capabilities & d.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        finally:
            fleet.close()
