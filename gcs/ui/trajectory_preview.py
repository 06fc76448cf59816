"""The trajectory preview: a trajectory's path in 3D, its flatness preview as uPlot
charts with limits, and a ghost vehicle showing position and attitude at the time
chosen on a slider (or played back). Built into whatever GUI container is open when
it is created (the Plan tab)."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import viser

from gcs.errors import InputError
from gcs.flatness import preview
from gcs.model import get_params
from gcs.trajectory import Trajectory, read_csv
from gcs.ui.preview_plots import chart_specs, decimate
from gcs.ui.trajectory_view import draw_trajectory
from gcs.ui.vehicle_marker import add_vehicle_marker

PREVIEW_RATE_HZ = 100.0


class TrajectoryPreview:
    def __init__(self, server: viser.ViserServer, params="crazyflie2", trajectories: dict[str, Path] | None = None):
        """trajectories: example files offered in a dropdown (name -> path)."""
        self.server = server
        self.params = get_params(params)
        self.trajectories = trajectories or {}
        self._lock = threading.Lock()
        self._t = np.zeros(1)
        self._states = None
        self._playing = False
        self._charts = []
        self.on_loaded = None  # called with (trajectory, name) after each load
        self._build_scene()
        self._build_gui()

    # ---- layout ----
    def _build_scene(self) -> None:
        self.ghost = add_vehicle_marker(self.server.scene, "/ghost", self.params)
        self.ghost.visible = False

    def _build_gui(self) -> None:
        gui = self.server.gui
        if self.trajectories:
            names = list(self.trajectories)
            self.picker = gui.add_dropdown("Preview file", options=names, initial_value=names[0])
            self.picker.on_update(lambda _: self._load_named(self.picker.value))
        self.summary = gui.add_markdown("No trajectory loaded.")
        self.slider = gui.add_slider("Time [s]", min=0.0, max=1.0, step=0.01, initial_value=0.0)
        self.slider.on_update(lambda _: self._show_time(self.slider.value))
        self.play = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
        self.play.on_click(lambda _: self._toggle_play())
        self.readout = gui.add_markdown("")
        self.plots_folder = gui.add_folder("Flatness preview")

    # ---- loading ----
    def _load_named(self, name: str) -> None:
        try:
            self.load(read_csv(self.trajectories[name]), name)
        except InputError as exc:
            self.server.add_notification("Trajectory did not load", str(exc), color="red")

    def load(self, traj: Trajectory, name: str = "trajectory") -> None:
        t, s = preview(traj, PREVIEW_RATE_HZ, self.params)
        d = traj.evaluate(t, derivatives=1)
        with self._lock:
            self._traj, self._t, self._states = traj, t, s
        _, vmax = draw_trajectory(self.server.scene, "/trajectory", d[0, :, :3], d[1, :, :3], s.feasible)
        length = float(np.sum(np.linalg.norm(np.diff(d[0, :, :3], axis=0), axis=1)))
        bad = np.flatnonzero(~s.feasible)
        feas = "feasible at every sample" if bad.size == 0 else (
            f"**infeasible** at {bad.size} samples, first at t = {t[bad[0]]:.2f} s "
            f"({', '.join(sorted(k for k, v in s.reasons.items() if v.any()))})")
        self.summary.content = (
            f"**{name}**: {traj.pieces} pieces, Duration {traj.duration:.2f} s, length {length:.2f} m, "
            f"max speed {vmax:.2f} m/s; params `{self.params.name}`; {feas}. "
            f"Path colour: blue slow, yellow fast, red infeasible."
        )
        self._rebuild_charts(t, s)
        self.slider.max = round(float(traj.duration), 2)
        self.slider.value = 0.0
        self.ghost.visible = True
        self._show_time(0.0)
        if self.on_loaded is not None:
            self.on_loaded(traj, name)

    def clear(self) -> None:
        """Forget the trajectory (the mission changed): path, ghost and charts go."""
        with self._lock:
            self._states = None
        self._playing = False
        try:
            self.server.scene.remove_by_name("/trajectory")
        except Exception:
            pass
        self.ghost.visible = False
        for chart in self._charts:
            chart.remove()
        self._charts = []
        self.summary.content = "No trajectory: press Plan."
        self.readout.content = ""

    def _rebuild_charts(self, t, s) -> None:
        for chart in self._charts:
            chart.remove()
        idx = decimate(t)
        sub = type(s)(**{k: (v[idx] if isinstance(v, np.ndarray) else v) for k, v in vars(s).items()})
        self._charts = []
        with self.plots_folder:
            for spec in chart_specs(t[idx], sub, self.params):
                self._charts.append(
                    self.server.gui.add_uplot(
                        data=tuple(np.asarray(a, dtype=float) for a in spec["data"]),
                        series=spec["series"],
                        title=spec["title"],
                        scales={"x": {"time": False}},
                        aspect=2.0,
                    )
                )

    # ---- time ----
    def _show_time(self, t_now: float) -> None:
        with self._lock:
            if self._states is None:
                return
            i = int(np.clip(np.searchsorted(self._t, t_now), 0, self._t.size - 1))
            pos = self._traj.evaluate(np.array([self._t[i]]), derivatives=0)[0, 0, :3]
            q = self._states.quaternion[i]
            thrust, omega, rotors = self._states.thrust[i], self._states.omega[i], self._states.rotor_speed[i]
            ok = bool(self._states.feasible[i])
        self.ghost.position = tuple(pos)
        self.ghost.wxyz = tuple(q)
        self.readout.content = (
            f"t = {self._t[i]:.2f} s: thrust {thrust:.3f} N, |w| {np.linalg.norm(omega):.2f} rad/s, "
            f"rotors {', '.join(f'{w:.0f}' for w in rotors)} rad/s{'' if ok else ' (infeasible)'}"
        )

    def _toggle_play(self) -> None:
        self._playing = not self._playing
        self.play.label = "Pause" if self._playing else "Play"
        if self._playing:
            threading.Thread(target=self._play_loop, daemon=True).start()

    def _play_loop(self) -> None:
        start_wall, start_t = time.monotonic(), float(self.slider.value)
        while self._playing:
            t_now = start_t + time.monotonic() - start_wall
            if t_now >= self.slider.max:
                t_now = self.slider.max
                self._playing = False
                self.play.label = "Play"
            self.slider.value = round(t_now, 2)
            time.sleep(1 / 30)
