"""The Replay tab: open a flight log (.tlog) from the logs folder and play it back with
the views of a live flight (each vehicle's estimate beside its truth, trails,
covariance, state in words, position-error plot): Play/Pause, a time slider to scrub,
and a speed."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from gcs.errors import InputError
from gcs.ui.colors import AXIS_COLORS
from gcs.ui.file_picker import FilePicker
from gcs.ui.fleet_panel import state_in_words
from gcs.ui.notify import notify
from gcs.ui.replay_data import load_replay, sample, tracking_error
from gcs.ui.vehicle_view import VehicleView

SPEEDS = ("0.25x", "0.5x", "1x", "2x", "5x", "10x")
FRAME_HZ = 30.0


class ReplayPanel:
    def __init__(self, server, logs_dir: Path):
        self.server = server
        self.logs_dir = Path(logs_dir)
        self.vehicles = {}
        self.views: dict[int, VehicleView] = {}
        self.duration = 0.0
        self._playing = False
        self._lock = threading.Lock()
        gui = server.gui
        self.files = FilePicker(gui, self.logs_dir, "*.tlog", "Log file", "Logs",
                                f"a .tlog in {self.logs_dir} (every flight is recorded there)", pick_newest=True)
        self.open_button = gui.add_button("Open")
        self.open_button.on_click(lambda e: self.open(self.files.path, e.client))
        self.info = gui.add_markdown("Open a flight log to replay it.")
        self.slider = gui.add_slider("Replay time [s]", min=0.0, max=1.0, step=0.05, initial_value=0.0, disabled=True)
        self.slider.on_update(lambda _: self.show(self.slider.value))
        self.controls = gui.add_button_group("Playback", options=("Play", "Pause"))
        self.controls.on_click(lambda e: self._play() if e.target.value == "Play" else self._pause())
        self.speed = gui.add_dropdown("Speed", options=SPEEDS, initial_value="1x")
        self.state = gui.add_markdown("")
        self.plot_folder = gui.add_folder("Position error (log)")
        self.plot = None

    # ---- opening ----
    def open(self, path: Path, client=None) -> None:
        self._pause()
        try:
            vehicles, duration = load_replay(path)
        except InputError as exc:
            notify(self.server, "Log did not open", str(exc), client=client)
            return
        with self._lock:
            for view in self.views.values():
                view.remove()
            self.vehicles, self.duration = vehicles, duration
            self.views = {vid: VehicleView(self.server, f"replay-{vid}", i) for i, vid in enumerate(vehicles)}
        self.info.content = (f"**{path.name}**: {len(vehicles)} vehicle{'s' if len(vehicles) != 1 else ''}, "
                             f"{duration:.1f} s of log (times as recorded by the ground).")
        self.slider.max = round(max(duration, 0.05), 2)
        self.slider.disabled = False
        self._draw_plot()
        self.slider.value = 0.0
        self.show(0.0)

    def _draw_plot(self) -> None:
        if self.plot is not None:
            self.plot.remove()
        grid = np.linspace(0.0, max(self.duration, 0.05), 600)
        data, series = [grid], [{"label": "t [s]"}]
        for i, (vid, v) in enumerate(self.vehicles.items()):
            t, err = tracking_error(v)
            data.append(np.interp(grid, t, np.nan_to_num(err, nan=0.0)) if t.size else np.zeros_like(grid))
            series.append({"label": f"vehicle {vid}", "stroke": AXIS_COLORS[i % 4], "width": 1.5})
        with self.plot_folder:
            self.plot = self.server.gui.add_uplot(data=tuple(data), series=tuple(series), title="Position error [m]",
                                                  scales={"x": {"time": False}}, aspect=2.0)

    # ---- showing ----
    def show(self, t: float) -> None:
        words = []
        with self._lock:
            for vid, v in self.vehicles.items():
                est, tru = sample(v.est, t), sample(v.tru, t)
                main = est or tru
                words.append(f"vehicle {vid}: **{state_in_words(v.mode_at(t), {}, False)}**")
                if main is None:
                    continue
                pos, q, var = main
                cov = np.diag(var) if est is not None and var is not None and np.all(np.isfinite(var)) else None
                self.views[vid].update(pos, q, cov, None if tru is None else tru[0], None if tru is None else tru[1])
        self.state.content = f"t = {t:.2f} s · " + " · ".join(words)

    # ---- playback ----
    def _play(self) -> None:
        if self._playing or not self.vehicles:
            return
        self._playing = True
        threading.Thread(target=self._loop, daemon=True).start()

    def _pause(self) -> None:
        self._playing = False

    def _loop(self) -> None:
        last = time.monotonic()
        t = float(self.slider.value)
        if t >= self.duration - 1e-6:
            t = 0.0
        while self._playing:
            time.sleep(1.0 / FRAME_HZ)
            now = time.monotonic()
            t += (now - last) * float(self.speed.value.rstrip("x"))
            last = now
            if t >= self.duration:
                t = self.duration
                self._playing = False
            self.slider.value = round(t, 2)
