"""gcs bench fleet (issue 14) runs end to end, small: real SITL processes, their bridges
(one site process, or one each), `gcs router`, the ground and the page's consumer;
every vehicle's telemetry is stamped and reaches the page. Behaviour only: the figures
are wall-clock benchmark figures on a shared machine, quoted, not asserted."""

from __future__ import annotations

import argparse

import pytest

from gcs.bench import fleet

pytestmark = pytest.mark.timeout(240)


@pytest.mark.parametrize("bridge,ui", [("site", True), ("vehicle", False)])
def test_bench_fleet_runs_and_hears_every_vehicle(bridge, ui):
    r = fleet.run(argparse.Namespace(vehicles=2, telemetry_hz=50.0, bridge=bridge, no_ui=not ui))
    assert r["vehicles"] == 2 and r["bridge"] == bridge and r["hosts"] == 1
    assert r["frames_rx"] > 0 and r["loss"] is not None
    assert r["latency_ms"]["samples"] > 0 and r["latency_ms"]["p50"] > 0
    assert r["odometry_hz_min"] > 5.0  # each vehicle's estimate stamped during the flight
    if r["sync_error"] is None:
        assert r["start_skew_ms"] is not None and r["start_skew_ms"] >= 0
    cpu = r["cpu_cores"]  # /proc: every kind of process used some CPU in the window
    assert {"sitl", "bridges", "router", "ground"} <= set(cpu) and all(c["cores"] > 0 for c in cpu.values())
    assert ("page" in cpu) == ui
    if ui:
        page = r["ui_frames_per_s"]
        assert page["vehicles"] == 2 and page["received"]["min"] > 5.0
    else:
        assert r["ui_frames_per_s"] is None


def test_bench_fleet_across_two_site_namespaces():
    """--hosts 2: the vehicles in two vehicle-site namespaces (gcs.netns), the router,
    ground and page in this one; skipped where namespaces cannot be made (mandatory with
    GCS_REQUIRE_NETNS=1, as .ci/run sets)."""
    import os
    import subprocess

    from tests.netns_required import require_netns

    require_netns(f"b{os.getpid() % 100000}")
    before = set(subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout.split())
    r = fleet.run(argparse.Namespace(vehicles=2, telemetry_hz=50.0, bridge="site", no_ui=True, hosts=2))
    assert r["hosts"] == 2 and "namespaces" in r["notes"]["hosts"]
    assert r["odometry_hz_min"] > 5.0  # both sites' vehicles heard through the router
    assert r["latency_ms"]["samples"] > 0 and r["cpu_cores"]["sitl"]["cores"] > 0
    after = set(subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout.split())
    assert after <= before  # the sites' namespaces are gone


def test_bench_fleet_refuses_more_hosts_than_vehicles():
    from gcs.errors import InputError

    with pytest.raises(InputError, match="--hosts"):
        fleet.run(argparse.Namespace(vehicles=2, telemetry_hz=50.0, bridge="site", no_ui=True, hosts=3))
