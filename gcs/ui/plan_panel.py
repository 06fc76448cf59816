"""The Plan tab: "Plan" orders the jobs, routes around the obstacles and fits the
minimum-snap trajectory in a worker thread (the page stays live, a progress bar
moves), then draws the route and the trajectory (coloured by speed, infeasible parts
red), a summary (length, Duration, pieces, time per stage, feasibility) and the
flatness preview with its time slider and ghost vehicle. A mission with a `fleet` is
planned as a fleet (gcs.planning.fleet_plan: allocation, one trajectory per vehicle,
deconfliction) and drawn by gcs.ui.fleet_plan_view: a route and a ghost per vehicle in
its colour, the conflicts, one time slider for every ghost; the flatness preview shows
the first vehicle's trajectory."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np

from gcs.errors import InputError
from gcs.trajectory import Trajectory
from gcs.ui.notify import notify
from gcs.ui.planner import PlanOutcome
from gcs.ui.trajectory_preview import TrajectoryPreview


class PlanPanel:
    def __init__(self, server, state, params, trajectories: dict[str, Path] | None = None, on_planned=None, planner=None,
                 fleet_planner=None):
        from gcs.ui.fleet_plan_view import FleetPlanView
        from gcs.ui.planner import plan_fleet_mission, plan_mission

        self.server = server
        self.state = state
        self.params = params
        self.on_planned = on_planned
        self.planner = planner or plan_mission
        self.fleet_planner = fleet_planner or plan_fleet_mission
        self.outcome: PlanOutcome | None = None
        self.fleet_outcome = None  # FleetOutcome of the last fleet plan
        self.trajectory: Trajectory | None = None  # what Upload sends: the plan, or a loaded file
        self.trajectory_name = ""
        self._generation = 0
        self._busy = False
        gui = server.gui
        self.plan_button = gui.add_button("Plan", icon=None)
        self.plan_button.on_click(lambda e: self.start(e.client))
        self.progress = gui.add_progress_bar(0.0, visible=False)
        self.stage = gui.add_markdown("Press **Plan** to order the jobs and fit a trajectory.")
        self.fleet_view = FleetPlanView(server, params)
        self.preview = TrajectoryPreview(server, params, trajectories)
        self.preview.on_loaded = self._file_loaded

    # ---- planning ----
    def start(self, client=None) -> None:
        if self._busy:
            notify(self.server, "Planning", "A plan is already being computed.", color="gray", client=client)
            return
        try:
            mission = self.state.mission()
        except InputError as exc:
            notify(self.server, "Cannot plan", str(exc), client=client)
            return
        self._busy = True
        self._generation += 1
        generation = self._generation
        self.plan_button.disabled = True
        self.progress.visible = True
        self.progress.value = 2.0
        self.stage.content = "Planning..."
        threading.Thread(target=self._work, args=(mission, generation, client), daemon=True).start()

    def _progress(self, fraction: float, text: str) -> None:
        self.progress.value = float(np.clip(fraction * 100.0, 2.0, 100.0))
        self.stage.content = f"Planning: {text}"

    def _work(self, mission, generation, client) -> None:
        t0 = time.perf_counter()
        fleet = getattr(mission, "fleet", None) is not None
        try:
            outcome = (self.fleet_planner if fleet else self.planner)(mission, progress=self._progress)
        except InputError as exc:
            self._finish()
            self.stage.content = f"**Plan failed:** {exc}"
            notify(self.server, "Plan failed", str(exc), client=client, auto_close=None)
            return
        except Exception as exc:  # an internal failure still tells the operator
            self._finish()
            self.stage.content = f"**Plan failed (internal error):** {exc!r}"
            notify(self.server, "Plan failed (internal error)", repr(exc), client=client, auto_close=None)
            return
        wall = (time.perf_counter() - t0) * 1e3
        if generation != self._generation:
            self._finish()
            return  # the mission changed meanwhile: this plan is stale
        if fleet:
            self._show_fleet(outcome, wall, client)
            return
        self.trajectory, self.trajectory_name = outcome.trajectory, "plan"
        self._draw_route(outcome.route)
        self.preview.load(outcome.trajectory, "plan")
        stages = ", ".join(f"{k} {v:.0f} ms" for k, v in outcome.timing_ms.items())
        feasible = "feasible" if outcome.feasible else "**infeasible** (red parts)"
        self.stage.content = (
            f"**Planned** {len(outcome.order)} jobs: length {outcome.length_m:.2f} m, Duration {outcome.trajectory.duration:.1f} s, "
            f"{outcome.trajectory.pieces} pieces, {feasible}. Stages: {stages} (total {wall:.0f} ms)."
        )
        if not outcome.feasible:
            notify(self.server, "Plan is not feasible", "Some parts exceed the vehicle's limits (drawn red).", client=client)
        self._finish()
        if self.on_planned is not None:
            self.on_planned(outcome.order)
        self.outcome = outcome  # published last, as a fleet plan's

    def _show_fleet(self, outcome, wall: float, client) -> None:
        """A fleet plan: routes, jobs by vehicle, conflicts, ghosts; nothing for the Fleet
        tab to upload (its vehicles fly one trajectory shifted: `gcs fly MISSION` flies
        fleet plans)."""
        from gcs.ui.fleet_plan_view import vehicle_color

        self.fleet_view.show(outcome)
        first = outcome.vehicles[0]
        self.preview.load(first.trajectory, f"fleet plan, {first.id}")
        self.trajectory, self.trajectory_name = None, "fleet plan"
        stages = ", ".join(f"{k} {v:.0f} ms" for k, v in outcome.timing_ms.items())
        self.stage.content = f"{outcome.summary} Stages: {stages} (total {wall:.0f} ms)."
        if not outcome.accepted:
            notify(self.server, "Fleet plan refused" if outcome.feasible else "Fleet plan is not feasible",
                   outcome.summary.replace("**", ""), client=client)
        self._finish()
        colors = {j: vehicle_color(k) for j, k in outcome.job_vehicles().items()}
        labels = {j: f"{j} {v.id} #{n + 1}" for v in outcome.vehicles for n, j in enumerate(v.jobs)}
        if self.on_planned is not None:
            self.on_planned(outcome.order, colors, labels)
        self.fleet_outcome = outcome  # published last: a reader that sees it sees the view, the preview and the jobs coloured

    def _finish(self) -> None:
        self._busy = False
        self.plan_button.disabled = False
        self.progress.visible = False

    def _draw_route(self, route: np.ndarray) -> None:
        if route is None or len(route) < 2:
            return
        pts = np.stack([route[:-1], route[1:]], axis=1)
        self.server.scene.add_line_segments("/route", pts, colors=(140, 140, 140), thickness=0.004)

    def _file_loaded(self, traj: Trajectory, name: str) -> None:
        self.trajectory, self.trajectory_name = traj, name

    def invalidate(self) -> None:
        """The mission changed: the plan no longer matches it."""
        self._generation += 1
        if self.fleet_outcome is not None:
            self.fleet_outcome = None
            self.fleet_view.clear()
            self.preview.clear()
            self.stage.content = "The mission changed: press **Plan** again."
        if self.outcome is None:
            return
        self.outcome = None
        if self.trajectory_name == "plan":
            self.trajectory = None
        try:
            self.server.scene.remove_by_name("/route")
        except Exception:
            pass
        self.preview.clear()
        self.stage.content = "The mission changed: press **Plan** again."
