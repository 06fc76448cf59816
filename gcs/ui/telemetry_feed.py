"""The page's telemetry: every ODOMETRY frame of every vehicle reaches the page's state,
and the scene is drawn from that state at the page's own rate (issue 14: "the page gets
every frame, drawn at its own rate").

Each vehicle has a subscription of its own on the fleet (gcs.fleet.Subscription: the
fleet's receive callback queues every ODOMETRY it parses; the queue is unbounded, so
nothing is dropped between the link and the page). A draw (FleetPanel's telemetry loop,
TELEMETRY_HZ) first takes every queued frame into the state, counting it, and keeps the
latest estimate and truth; then it redraws each vehicle that has a newer estimate than
the last one drawn. So a frame is *received* when it enters the page's state and
*drawn* when a draw showed it or a later one: a 50 Hz vehicle drawn at 40 Hz has every
frame received and 40 draws a second."""

from __future__ import annotations

import threading

import numpy as np

from gcs.link import dialect, frames

TELEMETRY_HZ = 40.0  # scene updates per vehicle and second (the page's draw rate)


class VehicleFeed:
    """One vehicle's frames into the page's state."""

    def __init__(self, vehicle, keep_stamps: bool = False):
        self.vehicle = vehicle
        self.sub = vehicle.subscribe({"ODOMETRY"}).__enter__()
        self.received = 0  # estimate frames taken into the state
        self.truth_received = 0
        self.drawn = 0  # draws that showed a new estimate
        self.last_t_us = 0  # time_usec of the latest estimate frame taken
        self.stamps: set[int] | None = set() if keep_stamps else None  # time_usec of every estimate frame
        self._estimate_msg = self._truth_msg = None
        self._fresh = False

    def take(self) -> int:
        """Every queued frame into the state; returns how many estimate frames came."""
        n = 0
        while True:
            m = self.sub.get_nowait()
            if m is None:
                return n
            if m.get_srcComponent() == dialect.TRUTH_COMPID:
                self._truth_msg = m
                self.truth_received += 1
                continue
            self._estimate_msg = m
            self._fresh = True
            self.received += 1
            self.last_t_us = int(m.time_usec)
            n += 1
            if self.stamps is not None:
                self.stamps.add(int(m.time_usec))

    def state(self):
        """(estimate, truth) as gcs.link.frames states (either None before its first frame)."""
        est = None if self._estimate_msg is None else frames.odometry_to_state(self._estimate_msg)
        truth = None if self._truth_msg is None else frames.odometry_to_state(self._truth_msg)
        return est, truth

    def close(self) -> None:
        self.sub.__exit__(None, None, None)


class TelemetryFeed:
    """The feeds of all vehicles and one draw step over them."""

    def __init__(self, keep_stamps: bool = False):
        self.keep_stamps = keep_stamps
        self.feeds: dict[int, VehicleFeed] = {}
        self.draws = 0  # draw steps run
        self.lock = threading.Lock()

    def add(self, vid: int, vehicle) -> VehicleFeed:
        with self.lock:
            if vid not in self.feeds:
                self.feeds[vid] = VehicleFeed(vehicle, self.keep_stamps)
            return self.feeds[vid]

    def draw(self, views: dict) -> None:
        """Take every frame, then redraw each vehicle with a newer estimate (views:
        vehicle id -> VehicleView)."""
        with self.lock:
            feeds = list(self.feeds.items())
        for _, feed in feeds:
            feed.take()
        fresh = [(views[vid], feed) for vid, feed in feeds if feed._fresh and vid in views]
        if fresh:
            # one batch for the whole step: a single wake-up of viser's sender, not one
            # per vehicle (VehicleView.update's own batch nests in it)
            with fresh[0][0].server.atomic():
                for view, feed in fresh:
                    est, truth = feed.state()
                    var = np.asarray(est.get("pos_var", [np.nan] * 3), float)
                    cov = np.diag(var) if np.all(np.isfinite(var)) else None
                    view.update(est["pos"], est["q"], cov, None if truth is None else truth["pos"],
                                None if truth is None else truth["q"])
                    feed._fresh = False
                    feed.drawn += 1
        self.draws += 1

    def counts(self) -> dict:
        """vehicle id -> (estimate frames received, draws that showed one)."""
        with self.lock:
            return {vid: (f.received, f.drawn) for vid, f in self.feeds.items()}

    def close(self) -> None:
        with self.lock:
            for f in self.feeds.values():
                f.close()
            self.feeds.clear()


# ---- the page's consumer in a process of its own (gcs bench fleet's ui_frames_per_s) ----
# python -m gcs.ui.telemetry_feed --connect tcp/127.0.0.1:PORT --ids 1,2,3 --out FILE:
# a routed fleet session (as `gcs serve --connect` opens), a feed and a VehicleView per
# vehicle on a viser server of its own (loopback, no browser), drawn at TELEMETRY_HZ.
# Prints READY; on stdin, "start" and "window" (or "end") mark the window the draws
# are counted in ("count" prints
# COUNT <estimate frames taken so far> <latest time_usec taken>). "end" may carry a JSON
# object {vehicle id: time_usec of its last frame in the window}: the consumer then goes
# on until it has taken a frame that late of every vehicle (at most LATE_S: a frame
# later than that counts as lost), else END_GRACE_S. Then it writes {"stamps": {id:
# [time_usec...]}, "drawn": {id: draws in the window}, "draws_per_s",
# "draw_step_cpu_ms": CPU time of one draw step} to FILE and exits.


END_GRACE_S = 1.0
LATE_S = 30.0


def _wait_for_last(feed, last: dict) -> None:
    """Until every vehicle's latest taken frame is at least last[id] (the window's end)."""
    import time

    deadline = time.monotonic() + LATE_S
    while time.monotonic() < deadline:
        with feed.lock:
            feeds = dict(feed.feeds)
        if all(feeds[int(v)].last_t_us >= int(t) for v, t in last.items() if int(v) in feeds):
            return
        time.sleep(0.05)  # the draw loop takes the frames; this only looks


def _draw_loop(feed, views, hz: float, stop: threading.Event, cpu: list) -> None:
    """Draws at `hz`; cpu[0] sums the CPU seconds of this thread's draw steps (what a
    step costs, whatever else the machine runs)."""
    import time

    period = 1.0 / hz
    while not stop.is_set():
        t0, c0 = time.monotonic(), time.thread_time()
        feed.draw(views)
        cpu[0] += time.thread_time() - c0
        stop.wait(max(0.0, period - (time.monotonic() - t0)))


def main(argv=None) -> int:
    import argparse
    import json
    import sys
    import time

    import rich
    import viser

    from gcs.atomic import write_text_atomic
    from gcs.fleet import Fleet
    from gcs.link import transport
    from gcs.ui.vehicle_view import VehicleView

    p = argparse.ArgumentParser(prog="python -m gcs.ui.telemetry_feed")
    p.add_argument("--connect", required=True)
    p.add_argument("--ids", required=True, help="vehicle ids, comma-separated (at most 50)")
    p.add_argument("--out", required=True)
    args = p.parse_args(argv)
    ids = [int(v) for v in args.ids.split(",")][:50]
    fleet = Fleet(transport.open_session(connect=[transport.check_endpoint(args.connect)], routed=True))
    fleet.own_session = True
    rich.reconfigure(stderr=True)  # viser's banner and "Server stopped": stdout carries READY only
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    feed = TelemetryFeed(keep_stamps=True)
    views = {vid: VehicleView(server, f"vehicle-{vid}", i) for i, vid in enumerate(ids)}
    for vid in ids:
        feed.add(vid, fleet.vehicle(vid))
    stop, cpu = threading.Event(), [0.0]
    thread = threading.Thread(target=_draw_loop, args=(feed, views, TELEMETRY_HZ, stop, cpu), daemon=True)
    thread.start()
    print(f"READY vehicles={len(ids)}", flush=True)
    marks = {}
    last = None
    for line in sys.stdin:
        word, _, rest = line.strip().partition(" ")
        if word in ("start", "window", "end"):
            marks[word] = ({vid: f.drawn for vid, f in feed.feeds.items()}, feed.draws, time.monotonic(), cpu[0])
        if word == "count":
            newest = max((f.last_t_us for f in feed.feeds.values()), default=0)
            print(f"COUNT {sum(f.received for f in feed.feeds.values())} {newest}", flush=True)
        if word == "end":
            last = json.loads(rest) if rest else None
            break
    if last:
        _wait_for_last(feed, last)
    else:
        time.sleep(END_GRACE_S)  # frames of the window still on their way
    stop.set()
    thread.join(5.0)
    feed.draw(views)  # the frames still queued
    if "start" in marks and "end" in marks:
        (d0, n0, t0, c0), (d1, n1, t1, c1) = marks["start"], marks.get("window", marks["end"])
        doc = {"stamps": {str(v): sorted(f.stamps) for v, f in feed.feeds.items()},
               "drawn": {str(v): d1[v] - d0[v] for v in d1}, "draws_per_s": (n1 - n0) / max(t1 - t0, 1e-9),
               "draw_hz": TELEMETRY_HZ, "draw_step_cpu_ms": 1e3 * (c1 - c0) / max(n1 - n0, 1)}
        write_text_atomic(args.out, json.dumps(doc))
    feed.close()
    fleet.close()
    server.stop()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
