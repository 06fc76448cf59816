"""A fleet across hosts (issue 14): three network namespaces, the ground and two vehicle
sites, joined through `gcs router` (zenoh-python in router mode) over veth pairs.

    root namespace: the router, listening on tcp/10.214.1.1 (ground), udp/10.214.2.1
                    (site A), udp/10.214.3.1 (site B), port 7447; no forwarding between
                    the subnets
    site A (2 SITL vehicles, ids 1-2) and site B (ids 3-4): each SITL talks UDP on its
        namespace's 127.0.0.1 to its bridge, the bridge connects to the router
    ground: this file run as a script (`--ground`) under `ip netns exec`: a Fleet on a
        client session of the router flies a short wall-clock trajectory on the four

One second into the synchronised flight site A's link is cut for 2 s (`ip link set
down`, 2 s, `up`: the sleep is the fault's duration, no outcome hangs on it). Checked:
the fleet reports site A's vehicles lost (liveliness, the router's 1 s lease) and
reachable again, their telemetry resumes, site B never notices; site A's vehicles hover
(link_lost stage 1 of the failsafe, once the silence passes fc_params link_timeout_us)
or, when the link was back sooner, finish the trajectory; they land when the ground
tells them, or on their own if the silence outlasted link_land_timeout_us too; no
command is applied twice (each commanded mode appears once on every vehicle's console);
the page (the Fleet tab, beside the ground's flight) shows site A's vehicles "link lost"
with a notice, then back, and site B's never.

Addresses: 10.214.0.0/16, only inside the namespaces made here (deleted in a finally).
Skipped where `ip netns` is not permitted; mandatory with GCS_REQUIRE_NETNS=1.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gcs.netns import Topology, ip as _ip
from tests.netns_required import require_netns

REPO = Path(__file__).resolve().parents[1]
PORT = 7447
TOPOLOGY = Topology({"ground": 1, "a": 2, "b": 3})  # 10.214.<n>.1 router side, .2 namespace side
NAMESPACES = TOPOLOGY.namespaces
router_ip, veth = TOPOLOGY.router_ip, TOPOLOGY.veth
SITE_IDS = {"a": [1, 2], "b": [3, 4]}
# The sites over Zenoh's UDP link: over TCP the router, closing site A's expired
# session on the black-holed link, stopped forwarding to site B too until the link came
# back (1.1-1.6 s, site B's failsafe tripped; gcs/commands/router.py)
PROTO = {"ground": "tcp", "a": "udp", "b": "udp"}
CUT_AT_S, CUT_FOR_S = 1.0, 2.0
# The router, closing the cut site's sessions, was once seen to withdraw and re-announce
# the other site's tokens within 4 ms (zenoh-python 1.10, peer-mode bridges over TCP): a
# loss shorter than this is that, not the link (the lease is 1 s).
GLITCH_S = 0.25


@pytest.fixture
def topology():
    require_netns(TOPOLOGY.tag)
    try:
        TOPOLOGY.make()
        yield NAMESPACES
    finally:
        TOPOLOGY.remove()


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _ready_line(proc, what: str, timeout: float = 60.0) -> str:
    import select

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        r, _, _ = select.select([proc.stdout], [], [], 0.2)
        if r:
            line = proc.stdout.readline()
            if not line:
                break
            if line.startswith(("READY", "STARTED")):
                return line
        elif proc.poll() is not None:
            break
    raise AssertionError(f"{what} did not start: {proc.stderr.read() if proc.poll() is not None else 'timeout'}")


def _modes(sitl) -> list[tuple[str, int]]:
    return [(m["mode"], m["link_lost"]) for m in sitl.modes()]


def test_fleet_across_namespaces_survives_a_site_cut(topology):
    from gcs.sitl import Simulation

    homes = _homes()
    router = subprocess.Popen([sys.executable, "-m", "gcs.commands.router",
                               *[a for role in NAMESPACES for a in ("--listen", f"{PROTO[role]}/{router_ip(role)}:{PORT}")]],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    sims, ground = [], None
    try:
        _ready_line(router, "router")
        for site in ("a", "b"):
            sims.append(Simulation(2, lockstep=False, ids=SITE_IDS[site], homes=[homes[i - 1] for i in SITE_IDS[site]],
                                   connect=f"{PROTO[site]}/{router_ip(site)}:{PORT}", netns=topology[site],
                                   seed=3 + len(sims)).start())
        ground = subprocess.Popen(["ip", "netns", "exec", topology["ground"], sys.executable, __file__, "--ground",
                                   f"tcp/{router_ip('ground')}:{PORT}"],
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, env=_env())
        started = json.loads(_ready_line(ground, "ground", timeout=120).split(" ", 1)[1])
        # the cut, one second into the flight (CLOCK_MONOTONIC is shared by the namespaces)
        time.sleep(max(0.0, started["t_start_monotonic_s"] + CUT_AT_S - time.monotonic()))
        site_if = veth("a")[1]
        _ip("link", "set", site_if, "down", netns=topology["a"])
        cut = [time.monotonic() - started["t_start_monotonic_s"]]
        time.sleep(CUT_FOR_S)  # the fault's duration
        _ip("link", "set", site_if, "up", netns=topology["a"])
        cut.append(time.monotonic() - started["t_start_monotonic_s"])
        ground.stdin.write("RESTORED\n")
        ground.stdin.flush()
        out, err = ground.communicate(timeout=180)
        assert ground.returncode == 0, err[-3000:]
        result = json.loads(out.strip().splitlines()[-1])
        print(json.dumps({"cut_s": cut, **{k: result[k] for k in ("events", "telemetry_after_restore", "silence_s",
                                                                  "telemetry_gap")},
                          "loss": {k: v["loss"] for k, v in result["stats"].items()}}))  # shown with -s
        _check(result, sims)
    finally:
        if ground is not None and ground.poll() is None:
            ground.kill()
        for s in sims:
            s.stop()
        router.terminate()
        router.wait(5)


def _check(result: dict, sims) -> None:
    events = result["events"]
    for vid in SITE_IDS["a"]:  # the fleet saw the cut site go and come back
        kinds = [k for v, k, _ in events if v == vid]
        assert "lost" in kinds and kinds[-1] == "reachable", (vid, events)
        assert result["telemetry_after_restore"][str(vid)] >= 50, result["telemetry_after_restore"]
    for vid in SITE_IDS["b"]:  # never out of reach: at most a token re-announced by the router
        assert _longest_loss(events, vid) < GLITCH_S, (vid, events)
    cut_a, site_b = sims
    for s in cut_a.sitls:  # the failsafe's doing, whichever stage the silence reached
        modes = _modes(s)
        after_follow = modes[[m for m, _ in modes].index("follow") + 1:]
        gap = result["telemetry_gap"][str(s.vehicle_id)][0]  # the silence, as the ground heard it
        if any(lost == 2 for _, lost in after_follow):  # stage 2: landed on its own
            assert gap > 5.0, (gap, modes)  # only after link_timeout_us + link_land_timeout_us
        # stage 1 (hover at link_timeout_us) or none (the link was back in time: the
        # trajectory went on to its end, then hover)
        assert after_follow[0] in (("hover", 1), ("hover", 0)), modes
    for s in site_b.sitls:
        assert all(lost == 0 for _, lost in _modes(s)), (s.vehicle_id, s.modes()[3:5])
    for s in cut_a.sitls + site_b.sitls:  # no command applied twice
        names = [m for m, _ in _modes(s)]
        for commanded in ("takeoff", "follow", "landing"):
            assert names.count(commanded) == 1, (s.vehicle_id, names)
        assert names[-1] == "idle", names
    for vid in (1, 2, 3, 4):
        assert result["final_mode"][str(vid)] == "idle" and result["landed"][str(vid)], result
    page = result["page"]  # the Fleet tab showed the cut site's vehicles lost, and only them
    for vid in SITE_IDS["a"]:
        assert page["lost_shown"][str(vid)] and f"Vehicle {vid}: link lost" in page["notices"], page
        assert "link lost" not in page["rows"][str(vid)], page  # and back once the link was
    for vid in SITE_IDS["b"]:  # (a router glitch the fleet reported would show too)
        assert not page["lost_shown"][str(vid)] or any(k == "lost" for v, k, _ in events if v == vid), page


def _longest_loss(events, vid: int) -> float:
    """The longest stretch vehicle `vid` was reported lost (s; inf if never back)."""
    longest, lost_at = 0.0, None
    for v, kind, t in events:
        if v != vid:
            continue
        if kind == "lost" and lost_at is None:
            lost_at = t
        elif kind == "reachable" and lost_at is not None:
            longest, lost_at = max(longest, t - lost_at), None
    return float("inf") if lost_at is not None else longest


# ---- the ground, in its own namespace ----

class _PageWatch:
    """The Fleet tab (FleetPanel on a viser server of its own in the ground namespace, no
    browser) beside the flight, and what its rows said: the texts each vehicle's row
    showed (sampled at 20 Hz by a thread of its own: it only looks) and the notices."""

    def __init__(self, fleet, ids, clock):
        import threading

        import rich
        import viser

        from gcs.ui.fleet_panel import FleetPanel

        rich.reconfigure(stderr=True)  # stdout carries STARTED and the result only
        self.server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
        self.panel = FleetPanel(self.server, fleet, None, dict(zip(ids, _homes())), clock)
        self.lost_shown = {vid: False for vid in ids}
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._watch, daemon=True)
        self.thread.start()

    def _watch(self) -> None:
        while not self.stop.wait(0.05):
            for vid, row in list(self.panel.rows.items()):
                if "link lost" in row.status.content:
                    self.lost_shown[vid] = True

    def result(self) -> dict:
        self.stop.set()
        self.thread.join(5)
        rows = {str(v): r.status.content for v, r in self.panel.rows.items()}
        return {"lost_shown": {str(v): x for v, x in self.lost_shown.items()}, "rows": rows,
                "notices": [t for t, _ in self.panel.notices]}

    def close(self) -> None:
        self.stop.set()
        self.panel.close()
        self.server.stop()


def _trajectory():
    """A 5 s straight line at 0.6 m height, 1 m along y (each vehicle from its home)."""
    import numpy as np

    from gcs.trajectory import Trajectory

    c = np.zeros((1, 4, 8))
    c[0, 2, 0] = 0.6
    c[0, 1, 1] = 0.2  # y(t) = 0.2 t
    return Trajectory([5.0], c)


def _homes():
    return [(float(i), 0.0, 0.0) for i in range(4)]


def _longest_gap(vehicle, t0: float) -> list:
    """[seconds, at (s from the start)] of the longest silence in the telemetry heard
    (over the last 2000 frames the fleet keeps the times of)."""
    ts = list(vehicle._rx_times)
    return max(([b - a, a - t0] for a, b in zip(ts, ts[1:])), default=[0.0, 0.0])


def _ground(endpoint: str) -> int:
    """Fly the four vehicles found through the router; print STARTED at the start,
    wait for RESTORED on stdin, then land and print the result JSON."""
    import numpy as np

    from gcs.clocks import WallClock
    from gcs.fleet import Fleet
    from gcs.flight_prep import HEARTBEAT_PERIOD_S, plan_flight
    from gcs.flight_prep import arm_and_take_off, wait_until
    from gcs.link import transport

    ids = SITE_IDS["a"] + SITE_IDS["b"]
    fleet = Fleet(transport.open_session(connect=[endpoint], routed=True))
    fleet.own_session = True
    page = None
    try:
        fleet.wait_for(ids, timeout=60)
        clock = WallClock()
        fleet.attach_clock(clock)
        page = _PageWatch(fleet, ids, clock)
        fleet.start_heartbeats(HEARTBEAT_PERIOD_S, ids)
        plan = plan_flight(_trajectory(), np.zeros(3), len(ids))
        vs = {vid: fleet.vehicle(vid) for vid in ids}
        uploads = {vid: vs[vid].upload(plan.pieces[vid]) for vid in ids}
        arm_and_take_off(vs, {vid: plan.height for vid in ids}, clock)
        sync = fleet.sync_start(ids, clock, upload_ids={v: uploads[v].upload_id for v in ids})
        t0 = sync["t_ground_us"] / 1e6
        print("STARTED " + json.dumps({"t_start_monotonic_s": t0}), flush=True)
        sys.stdin.readline()  # RESTORED: the cut is over
        fleet.wait_for(ids, timeout=60)
        before = {vid: vs[vid].frames_rx for vid in ids}
        wait_until(clock, lambda: all(vs[v].frames_rx - before[v] >= 50 for v in ids), 10.0)
        after = {str(vid): vs[vid].frames_rx - before[vid] for vid in ids}
        gaps = {str(vid): _longest_gap(vs[vid], t0) for vid in ids}
        clock.wait(max(0.0, t0 + plan.trajectory.duration + 0.3 - clock.now_us() / 1e6))
        for vid in ids:
            if vs[vid].mode not in ("landing", "idle"):
                vs[vid].land()
        wait_until(clock, lambda: all(vs[v].mode == "idle" and vs[v].custom.get("landed") for v in ids), 30.0)
        events = [(vid, kind, t - t0) for t, vid, kind in list(fleet.events)]
        silence = {}
        for vid in ids:
            lost = [t for v, k, t in events if v == vid and k == "lost"]
            back = [t for v, k, t in events if v == vid and k == "reachable" and lost and t > lost[0]]
            silence[str(vid)] = (back[-1] - lost[0]) if lost and back else 0.0
        print(json.dumps({"events": events, "telemetry_after_restore": after, "silence_s": silence,
                          "final_mode": {str(v): vs[v].mode for v in ids},
                          "telemetry_gap": gaps,
                          "landed": {str(v): bool(vs[v].custom.get("landed")) for v in ids},
                          "page": page.result(),
                          "stats": {str(k): v for k, v in fleet.stats().items()}}), flush=True)
    finally:
        if page is not None:
            page.close()
        fleet.close()
    return 0


if __name__ == "__main__" and sys.argv[1:2] == ["--ground"]:
    sys.exit(_ground(sys.argv[2]))
