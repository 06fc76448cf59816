"""The Fleet tab: every vehicle the fleet sees, its state in words, battery, link
rate, loss and latency, and the actions Upload (with progress), Start (all selected
vehicles start in sync), Land and Stop (emergency, no confirmation), per vehicle and
for all; a live plot of each vehicle's position error (estimate to setpoint; its axis
scaled to the data); the vehicles drawn in the scene from every telemetry frame
(gcs.ui.telemetry_feed). A vehicle that lands for low battery (its STATUSTEXT of
severity WARNING or worse starting "low battery") says so in its row and in a
notification. Each flight is recorded as a new .tlog in the logs folder."""

from __future__ import annotations

import logging
import threading
import time
from collections import deque

import numpy as np

from gcs.errors import InputError
from gcs.ui.notify import notify
from gcs.ui.telemetry_feed import TELEMETRY_HZ, TelemetryFeed
from gcs.ui.vehicle_view import VehicleView

_log = logging.getLogger(__name__)

STATUS_HZ = 4.0  # text and plot updates
PLOT_WINDOW_S = 30.0
ACTIONS = ("Upload", "Start", "Land", "Stop")
MAV_SEVERITY_WARNING = 4  # MAVLink MAV_SEVERITY: 0 emergency .. 7 debug
LOW_BATTERY = "low battery"  # how the SITL's warning starts (it then lands)
ERROR_AXIS_STEPS = (0.01, 0.02, 0.05)  # x 10^k m: the position-error axis' tops


def error_axis_top(errors, current: float | None = None) -> float:
    """The top of the position-error axis [m]: the smallest 1-2-5 step at least 1.2 x
    the largest error (5 cm at least); kept while the data stay between 30 % and 100 %
    of it, so the axis does not jump at every update."""
    peak = float(np.nanmax(errors)) if np.size(errors) else 0.0
    peak = peak if np.isfinite(peak) else 0.0
    if current is not None and 0.3 * current <= max(peak, 0.015) and peak <= current:
        return current
    want = max(1.2 * peak, 0.05)
    k = 0
    while True:
        for step in ERROR_AXIS_STEPS:
            top = round(step * 10**k, 10)
            if top >= want:
                return top
        k += 1


def is_low_battery(m) -> bool:
    """A STATUSTEXT saying the vehicle lands for low battery."""
    text = m.text if isinstance(m.text, str) else bytes(m.text).decode(errors="replace")
    return int(m.severity) <= MAV_SEVERITY_WARNING and text.rstrip("\x00").strip().lower().startswith(LOW_BATTERY)


def state_in_words(mode: str | None, custom: dict, flown: bool) -> str:
    """idle, armed, takeoff, flying, landing, landed, emergency (or unknown)."""
    if mode is None:
        return "unknown"
    if mode in ("hover", "follow"):
        return "flying"
    if mode == "idle" and flown and custom.get("landed"):
        return "landed"
    return mode


# ESTIMATOR_STATUS flags in words (the SITL's meaning: sitl_main.c estimator_flags)
ESTIMATOR_WORDS = ((1, "att"), (2, "vel-h"), (4, "vel-v"), (8, "pos-h rel"), (16, "pos-h abs"), (32, "pos-v abs"),
                   (64, "pos-v agl"), (128, "AIDING LOST"), (1024, "GATED"))
ESTIMATOR_COUNTERS = ("est_acc", "est_gate", "est_late", "est_drop", "est_bad", "est_land")


def estimator_text(flags: int | None, counters: dict) -> str:
    """One line: the ESTIMATOR_STATUS flags and the est_* counters (NAMED_VALUE_FLOAT)."""
    if flags is None and not counters:
        return "estimator: no status yet"
    words = [w for bit, w in ESTIMATOR_WORDS if flags is not None and flags & bit]
    counts = ", ".join(f"{k[4:]} {int(counters[k])}" for k in ESTIMATOR_COUNTERS if k in counters)
    return f"estimator: {' · '.join(words) or 'no flags'}" + (f" — {counts}" if counts else "")


# what each vehicle is, from AUTOPILOT_VERSION.flight_custom_version (the CRTP bridge:
# gcs/link/crtp_bridge.py kind(); the SITL: sitl-mav)
KINDS = {"crtp-fc": "CRTP, our flight core", "crtp-bc": "CRTP, stock Crazyflie firmware", "sitl-mav": "MAVLink SITL"}


def kind_in_words(custom_version) -> str:
    tag = bytes(custom_version).split(b"\0", 1)[0].decode(errors="replace")
    return KINDS.get(tag, f"MAVLink ({tag})" if tag else "MAVLink")


class VehicleRow:
    """GUI and scene of one vehicle."""

    def __init__(self, panel, vid: int, index: int):
        self.vid = vid
        self.flown = False
        self.uploaded = None  # (upload id, prepared trajectory, takeoff height)
        self.battery = None  # (volts, percent)
        self.low_battery = None  # the vehicle's low-battery warning, until the next Start
        self.errors = deque(maxlen=int(PLOT_WINDOW_S * STATUS_HZ))
        gui = panel.server.gui
        with panel.vehicles_folder:
            self.status = gui.add_markdown(f"**Vehicle {vid}**: waiting for telemetry")
            self.estimator = gui.add_markdown(estimator_text(None, {}))
            self.est_flags, self.est_counters = None, {}
            self.kind = None  # kind_in_words, once the vehicle said
            self.progress = gui.add_progress_bar(0.0, visible=False)
            self.buttons = gui.add_button_group(f"Vehicle {vid}", options=ACTIONS)
            self.buttons.on_click(lambda e: panel.act(e.target.value, [self.vid], e.client))
        self.view = VehicleView(panel.server, f"vehicle-{vid}", index)


FLEET_HOME_TOLERANCE_M = 0.05  # a page vehicle flies the fleet route that starts this close to it
FLOWN_MARGIN_S = 5.0  # after the planned end: a vehicle that never reported follow (a
# START it refused, or reports a starved ground did not read) is landed then


def _wait_until_flown(vs: dict, planned_s: float) -> None:
    """Until every vehicle has flown its trajectory, by what the vehicles report: each
    was seen in follow and none is in it any more (each returns to hover at its end, or
    was landed or stopped meanwhile). A vehicle never seen following ends the wait at
    the planned end plus FLOWN_MARGIN_S. The bound only decides when to give up."""
    seen = set()
    give_up = time.monotonic() + planned_s + FLOWN_MARGIN_S
    while time.monotonic() < give_up:
        following = {vid for vid, v in vs.items() if v.mode == "follow"}
        seen |= following
        if not following and (seen == set(vs) or any(v.mode not in ("hover", "follow") for v in vs.values())):
            return
        time.sleep(0.1)


class FleetPanel:
    def __init__(self, server, fleet, plan_panel, homes: dict[int, np.ndarray], clock, logs_dir=None, mission_start=None):
        """homes: vehicle id -> home position (ENU); vehicle i flies the trajectory
        shifted by home_i - mission start."""
        self.server = server
        self.fleet = fleet
        self.plan_panel = plan_panel
        self.homes = {int(k): np.asarray(v, float) for k, v in homes.items()}
        self.clock = clock
        self.logs_dir = logs_dir
        self.mission_start = mission_start  # callable -> (3,) or None
        self.rows: dict[int, VehicleRow] = {}
        self._lock = threading.Lock()
        self._busy: set[int] = set()
        self._battery_subs = {}
        self._flight_log = None
        self.on_log_closed = None  # called with the path of each finished flight log
        self._seen_events = 0.0  # time of the last fleet event shown
        self.feed = TelemetryFeed()  # every ODOMETRY frame into the page's state
        self.notices: deque = deque(maxlen=200)  # (title, body) of every notification sent, newest last
        self.error_top = None  # the position-error axis' top [m]
        gui = server.gui
        self.summary = gui.add_markdown("Looking for vehicles...")
        self.all_buttons = gui.add_button_group("All vehicles", options=ACTIONS,
                                                hint="Start: all vehicles start their trajectories in sync; Stop: motors off at once")
        self.all_buttons.on_click(lambda e: self.act(e.target.value, sorted(self.rows), e.client))
        self.plot_folder = gui.add_folder("Position error")
        self.vehicles_folder = gui.add_folder("Vehicles")
        self.plot = None
        self._plot_t0 = time.monotonic()
        self._running = True
        threading.Thread(target=self._telemetry_loop, name="ui-telemetry", daemon=True).start()
        threading.Thread(target=self._latency_loop, name="ui-latency", daemon=True).start()

    def _latency_loop(self) -> None:
        """A TIMESYNC round trip per vehicle every few seconds: the link latency shown."""
        while self._running:
            time.sleep(3.0)
            for vid in list(self.rows):
                if vid in self._busy:
                    continue  # an upload or a start is using the link
                try:
                    self.fleet.vehicle(vid).timesync(self.clock, samples=1, timeout=0.2)
                    if self.rows[vid].kind is None:
                        self._ask_kind(vid)
                except Exception as exc:  # a probe lost or a vehicle gone: the next one retries
                    _log.debug("vehicle %s: latency probe failed: %s", vid, exc)

    def _ask_kind(self, vid: int) -> None:
        """AUTOPILOT_VERSION asked for (it comes through the row's subscription); a
        vehicle that does not know the request is plain MAVLink."""
        v = self.fleet.vehicle(vid)
        d = v.dialect
        if v.command(d.MAV_CMD_REQUEST_MESSAGE, (148,), retries=2) != d.MAV_RESULT_ACCEPTED:
            self.rows[vid].kind = "MAVLink"

    # ---- rows ----
    def _ensure_rows(self) -> None:
        for vid in self.fleet.reachable():
            if vid not in self.rows:
                self.rows[vid] = VehicleRow(self, vid, len(self.rows))
                v = self.fleet.vehicle(vid)
                self.feed.add(vid, v)
                self._battery_subs[vid] = v.subscribe({"SYS_STATUS", "ESTIMATOR_STATUS", "NAMED_VALUE_FLOAT",
                                                       "AUTOPILOT_VERSION", "STATUSTEXT"}).__enter__()
                self._rebuild_plot()

    def _rebuild_plot(self) -> None:
        if self.plot is not None:
            self.plot.remove()
        ids = sorted(self.rows)
        from gcs.ui.colors import AXIS_COLORS

        series = ({"label": "t [s]"},) + tuple({"label": f"vehicle {v}", "stroke": AXIS_COLORS[i % 4], "width": 1.5} for i, v in enumerate(ids))
        data = tuple(np.zeros(2) for _ in range(len(ids) + 1))
        with self.plot_folder:
            self.error_top = error_axis_top([])
            self.plot = self.server.gui.add_uplot(data=data, series=series, title="Position error [m] (estimate to setpoint; 0 on the ground)",
                                                  scales={"x": {"time": False}, "y": {"auto": False, "range": (0.0, self.error_top)}},
                                                  aspect=2.0)

    # ---- telemetry ----
    def _telemetry_loop(self) -> None:
        period, next_status = 1.0 / TELEMETRY_HZ, 0.0
        while self._running:
            t0 = time.monotonic()
            try:
                self._ensure_rows()
                self.feed.draw({vid: row.view for vid, row in list(self.rows.items())})
                if t0 >= next_status:
                    next_status = t0 + 1.0 / STATUS_HZ
                    self._status()
            except Exception as exc:  # keep the loop alive; say why once
                self.summary.content = f"Telemetry error: {exc!r}"
            time.sleep(max(0.0, period - (time.monotonic() - t0)))

    def _status(self) -> None:
        # the fleet's events are a bounded deque: follow them by time, not by index
        for t, vid, what in list(self.fleet.events):
            if t <= self._seen_events:
                continue
            self._seen_events = t
            if what == "lost":
                self._notify(f"Vehicle {vid}: link lost", "No frames from the vehicle: it hovers, then lands on its own.")
        now = time.monotonic() - self._plot_t0
        columns = [now]
        for vid, row in sorted(self.rows.items()):
            v = self.fleet.vehicle(vid)
            sub = self._battery_subs.get(vid)
            while sub is not None:
                m = sub.get(0)
                if m is None:
                    break
                self.take_message(row, m)
            row.estimator.content = estimator_text(row.est_flags, row.est_counters)
            row.status.content = self.row_text(row, v)
            err = 0.0  # on the ground (uPlot draws no NaN)
            if v.estimate is not None and v.setpoint is not None and v.mode in ("takeoff", "hover", "follow", "landing"):
                err = float(np.linalg.norm(np.asarray(v.estimate["pos"]) - np.asarray(v.setpoint["pos"])))
            row.errors.append((now, err))
            columns.append(err)
        n = len(self.rows)
        self.summary.content = f"{n} vehicle{'s' if n != 1 else ''} reachable" if n else "Looking for vehicles..."
        if self.plot is not None and self.rows:
            rows = sorted(self.rows.items())
            length = min(len(r.errors) for _, r in rows)
            if length >= 2:
                t = np.array([e[0] for e in rows[0][1].errors][-length:])
                data = [t] + [np.array([e[1] for e in r.errors][-length:]) for _, r in rows]
                top = error_axis_top(np.concatenate(data[1:]), self.error_top)
                with self.server.atomic():
                    if top != self.error_top:  # uPlot's own range of all-zero data is 0..100
                        self.error_top = top
                        self.plot.scales = {"x": {"time": False}, "y": {"auto": False, "range": (0.0, top)}}
                    self.plot.data = tuple(data)

    def take_message(self, row: VehicleRow, m) -> None:
        """One message of the row's subscription into the row's state."""
        t = m.get_type()
        if t == "ESTIMATOR_STATUS":
            row.est_flags = int(m.flags)
        elif t == "NAMED_VALUE_FLOAT":
            name = m.name.rstrip("\x00") if isinstance(m.name, str) else m.name.decode(errors="replace").rstrip("\x00")
            if name in ESTIMATOR_COUNTERS:
                row.est_counters[name] = m.value
        elif t == "AUTOPILOT_VERSION":
            row.kind = kind_in_words(m.flight_custom_version)
        elif t == "STATUSTEXT":
            if is_low_battery(m):
                row.low_battery = m.text.rstrip("\x00").strip() if isinstance(m.text, str) else LOW_BATTERY
                batt = f" at {row.battery[0]:.2f} V ({row.battery[1]} %)" if row.battery else ""
                self._notify(f"Vehicle {row.vid}: low battery", f"The vehicle lands{batt}: {row.low_battery}.",
                             color="orange", auto_close=None)
        elif t == "SYS_STATUS":
            row.battery = (m.voltage_battery / 1000.0, m.battery_remaining)

    def row_text(self, row: VehicleRow, v) -> str:
        """The row's line: state (and why it lands), kind, battery, link."""
        link = v.link_stats()
        words = state_in_words(v.mode, v.custom, row.flown) if v.reachable else "link lost"
        if row.low_battery:
            words += " (low battery)"
        batt = f"{row.battery[0]:.2f} V ({row.battery[1]} %)" if row.battery else "battery ?"
        if row.low_battery:
            batt = f"**{batt}: {row.low_battery}**"
        lat = f"{link['latency_ms']:.1f} ms" if link["latency_ms"] is not None else "? ms"
        up = " · trajectory uploaded" if row.uploaded else ""
        return (f"**Vehicle {row.vid}: {words}** · {row.kind or 'kind ?'} · {batt} · link {link['rate_hz']:.0f} Hz, "
                f"loss {100 * link['loss']:.1f} %, latency {lat}{up}")

    def _notify(self, title: str, body: str, **kw) -> None:
        """A notification to every tab (or kw client), remembered in self.notices."""
        self.notices.append((title, body))
        notify(self.server, title, body, **kw)

    # ---- actions ----
    def act(self, action: str, ids: list[int], client=None) -> None:
        if action == "Stop":  # emergency: at once, on the callback thread, no confirmation
            for vid in ids:
                threading.Thread(target=self._stop_one, args=(vid, client), daemon=True).start()
            return
        busy = [v for v in ids if v in self._busy]
        if busy:
            notify(self.server, f"{action} not started", f"Vehicle {', '.join(map(str, busy))} is busy with another action.", client=client)
            return
        worker = {"Upload": self._upload, "Start": self._start, "Land": self._land}[action]
        threading.Thread(target=self._run, args=(worker, action, ids, client), daemon=True).start()

    def _run(self, worker, action, ids, client) -> None:
        with self._lock:
            self._busy.update(ids)
        try:
            worker(ids, client)
        except (InputError, RuntimeError, TimeoutError) as exc:
            notify(self.server, f"{action} failed", str(exc), client=client, auto_close=None)
        except Exception as exc:
            notify(self.server, f"{action} failed (internal error)", repr(exc), client=client, auto_close=None)
        finally:
            with self._lock:
                self._busy.difference_update(ids)

    def _prepared(self, vid: int):
        """The trajectory this vehicle flies: shifted to its home, ground parts cut (the
        commander takes off and lands), an approach from the hover point prepended."""
        from gcs.flight_prep import approach, trim_ground

        traj = self.plan_panel.trajectory
        outcome = getattr(self.plan_panel, "fleet_outcome", None)
        if traj is None and outcome is not None:
            return self._fleet_route(vid, outcome)
        if traj is None:
            raise InputError("nothing to upload: press Plan first (or preview a trajectory file)")
        start = self.mission_start() if self.mission_start else None
        p0 = traj.evaluate([0.0], 0)[0, 0, :3]
        home0 = np.asarray(start, float) if start is not None else np.array([p0[0], p0[1], 0.0])
        offset = self.homes[vid] - self.homes[min(self.homes)]
        flown, height = trim_ground(traj, home0)
        shifted = flown.shifted(offset)
        return approach(shifted, home0 + offset + [0, 0, height]), height

    def _fleet_route(self, vid: int, outcome):
        """A fleet plan: the route of the fleet vehicle whose home is where vehicle
        `vid` stands (within FLEET_HOME_TOLERANCE_M), as `gcs fly` flies it: it starts
        at the take-off point above the home (the commander takes off there), and all
        start together at the plan's time 0, on which its separation holds (so nothing
        is cut from its start)."""

        if not outcome.accepted:
            raise InputError(f"the fleet plan is not accepted ({outcome.summary}): change the mission and plan again")
        home = self.homes[vid]
        for p in outcome.vehicles:
            if np.linalg.norm(np.asarray(p.home, float) - home) <= FLEET_HOME_TOLERANCE_M:
                height = float(p.trajectory.evaluate([0.0], 0)[0, 0, 2] - p.home[2])
                return p.trajectory, height
        starts = ", ".join(f"{p.id} at ({p.home[0]:g}, {p.home[1]:g}, {p.home[2]:g})" for p in outcome.vehicles)
        raise InputError(f"vehicle {vid} stands at ({home[0]:g}, {home[1]:g}, {home[2]:g}), where no vehicle of the "
                         f"fleet plan starts ({starts}): serve the fleet mission (`gcs serve --mission FILE`) to "
                         "stand the vehicles at its homes")

    def _upload(self, ids, client) -> None:
        from gcs.flight_prep import check_capacity, check_flyable
        from gcs.link.upload import pieces_from_trajectory

        for vid in ids:
            row = self.rows[vid]
            traj, height = self._prepared(vid)
            pieces = pieces_from_trajectory(traj)
            check_flyable(pieces, f"vehicle {vid}")  # the vehicle's rules, before any byte is sent
            check_capacity(self.fleet.vehicle(vid), pieces, f"vehicle {vid}")  # asked, not assumed
            row.progress.value = 0.0
            row.progress.visible = True
            row.status.content = f"uploading {len(pieces)} pieces..."

            def shown(done, count, bar=row.progress):
                bar.value = 100.0 * done / count

            try:
                result = self.fleet.vehicle(vid).upload(pieces, progress=shown)
            except Exception as exc:
                raise RuntimeError(f"vehicle {vid}: upload failed, its previous trajectory is kept ({exc})") from None
            finally:
                row.progress.visible = False
            row.uploaded = (result.upload_id, traj, height)
            notify(self.server, f"Vehicle {vid}: uploaded", f"{len(pieces)} pieces in {result.elapsed_s * 1e3:.0f} ms, CRC checked.",
                   color="green", client=client, auto_close=4.0)

    def _start(self, ids, client) -> None:
        from gcs.flight_prep import arm_and_take_off
        from gcs.logs.tlog import open_new_log

        missing = [v for v in ids if self.rows[v].uploaded is None]
        if missing:
            raise InputError(f"vehicle {', '.join(map(str, missing))}: no trajectory uploaded (press Upload first)")
        if self.logs_dir is not None:
            self._flight_log = open_new_log(self.logs_dir)
            self.fleet.tlog = self._flight_log
        try:
            vs = {vid: self.fleet.vehicle(vid) for vid in ids}
            for vid in ids:
                self.rows[vid].view.clear_trail()
                self.rows[vid].low_battery = None
            arm_and_take_off(vs, {vid: self.rows[vid].uploaded[2] for vid in ids}, self.clock)
            for vid in ids:
                self.rows[vid].flown = True
            time.sleep(0.5)
            sync = self.fleet.sync_start(ids, self.clock, lead_s=0.5, upload_ids={v: self.rows[v].uploaded[0] for v in ids})
            duration = max(self.rows[v].uploaded[1].duration for v in ids)
            notify(self.server, "Started", f"Vehicles {', '.join(map(str, ids))} start together in 0.5 s "
                   f"(clock offsets from TIMESYNC, round trips {max(sync['rtt_s'].values()) * 1e3:.1f} ms at most).",
                   color="blue", client=client, auto_close=4.0)
            _wait_until_flown(vs, 0.5 + duration)
            for vid in ids:
                if vs[vid].mode in ("hover", "follow"):
                    vs[vid].land()
            deadline = time.monotonic() + 30.0
            while time.monotonic() < deadline and not all(vs[v].mode in ("idle", "emergency") for v in ids):
                time.sleep(0.1)
            time.sleep(1.0)  # the log also holds the vehicles at rest on the floor
        finally:
            self._close_log()

    def _close_log(self) -> None:
        if self._flight_log is not None:
            self.fleet.tlog = None
            self._flight_log.close()
            notify(self.server, "Flight log", f"written to {self._flight_log.path}", color="gray", auto_close=6.0)
            if self.on_log_closed is not None:
                self.on_log_closed(self._flight_log.path)
            self._flight_log = None

    def _land(self, ids, client) -> None:
        for vid in ids:
            if self.fleet.vehicle(vid).land() != 0:
                raise RuntimeError(f"vehicle {vid}: landing refused (state {self.fleet.vehicle(vid).mode})")

    def _stop_one(self, vid, client) -> None:
        try:
            self.fleet.vehicle(vid).emergency_stop()
        except Exception as exc:
            notify(self.server, f"Vehicle {vid}: Stop not confirmed", str(exc), client=client, auto_close=None)

    def close(self) -> None:
        self._running = False
        self._close_log()
        self.feed.close()
