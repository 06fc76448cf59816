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


class VehicleFeed:
    """One vehicle's frames into the page's state."""

    def __init__(self, vehicle, keep_stamps: bool = False):
        self.vehicle = vehicle
        self.sub = vehicle.subscribe({"ODOMETRY"}).__enter__()
        self.received = 0  # estimate frames taken into the state
        self.truth_received = 0
        self.drawn = 0  # draws that showed a new estimate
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
        for vid, feed in feeds:
            feed.take()
            view = views.get(vid)
            if view is None or not feed._fresh:
                continue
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
