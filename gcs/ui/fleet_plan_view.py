"""The plan of a fleet mission on the page (issue 14): each vehicle's planned route in
its own colour (the colour of its marker in the Fleet tab), the jobs coloured by the
vehicle that flies them (MissionView.job_colors), the conflicts marked, and a time
slider that moves every vehicle's ghost along its own planned trajectory.

Conflicts, as gcs.planning.deconflict checks them: the scaled separation
s = sqrt((dx^2 + dy^2) / h^2 + dz^2 / v^2) of two vehicles at the same instant, on a
grid of 1 cm of path at the fastest speed. The marks are
- every stretch of time where two vehicles' trajectories *before deconfliction* (the
  plans without the delays the deconfliction inserted) come inside the ellipsoid
  (s < 1): red, at the instant of the stretch's smallest s, a segment between the two
  vehicles and a label "cf2-cf3 s 0.85 at 13.4 s (before deconfliction)";
- the closest approach of the flown plan (after deconfliction; the report's
  min_scaled_separation, pair and t_s): orange, or red when it is still under 1.0
  (the plan is refused)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.planning.deconflict import PATH_STEP_M, scaled_separation
from gcs.trajectory import Trajectory
from gcs.ui.vehicle_marker import add_vehicle_marker
from gcs.ui.vehicle_view import VEHICLE_COLORS

MAX_CONFLICT_MARKS = 24  # scene nodes bounded, whatever the plan
CONFLICT_COLOR = (220, 30, 30)
CLOSEST_COLOR = (245, 140, 0)
PATH_SAMPLES_PER_S = 50
ROOT = "/fleet_plan"


def vehicle_color(index: int) -> tuple[int, int, int]:
    """The colour of fleet vehicle `index` (mission order): its route, jobs and ghost."""
    return VEHICLE_COLORS[index % len(VEHICLE_COLORS)]


def without_holds(traj: Trajectory, holds: dict) -> Trajectory:
    """The trajectory before gcs.planning.deconflict.with_holds(traj, holds): the
    constant piece inserted before original piece i sits at i + (holds before i)."""
    if not holds:
        return traj
    inserted = {i + k for k, i in enumerate(sorted(holds))}
    keep = [j for j in range(traj.pieces) if j not in inserted]
    return Trajectory(traj.durations[keep], traj.coeffs[keep])


@dataclass
class Mark:
    """A conflict (s < 1 before deconfliction) or the closest approach (after)."""

    vehicles: tuple  # two vehicle ids
    t_s: float
    scaled: float
    points: np.ndarray  # (2, 3): the two vehicles' positions at t_s
    kind: str  # "conflict" or "closest"

    def text(self) -> str:
        when = "before deconfliction" if self.kind == "conflict" else "closest, as flown"
        return f"{self.vehicles[0]}-{self.vehicles[1]} s {self.scaled:.2f} at {self.t_s:.1f} s ({when})"


def _grid(trajs, speed: float) -> np.ndarray:
    t1 = max(t.duration for t in trajs)
    dt = PATH_STEP_M / max(speed, 1e-3)
    return np.arange(0.0, t1 + dt, dt)


def conflict_marks(trajs, ids, sep, speed: float, limit: int = MAX_CONFLICT_MARKS) -> list:
    """One Mark per stretch of time where a pair is inside the separation ellipsoid
    (s < 1), at the stretch's smallest s; in time order, at most `limit`."""
    t = _grid(trajs, speed)
    P = [tr.evaluate(t, 0)[0, :, :3] for tr in trajs]  # clamped: the end point after the end
    marks = []
    for a in range(len(P)):
        for b in range(a + 1, len(P)):
            s = scaled_separation(P[a] - P[b], sep.horizontal, sep.vertical)
            inside = np.r_[False, s < 1.0, False].astype(np.int8)
            edges = np.flatnonzero(np.diff(inside))
            for lo, hi in zip(edges[::2], edges[1::2]):
                i = lo + int(np.argmin(s[lo:hi]))
                marks.append(Mark((ids[a], ids[b]), float(t[i]), float(s[i]), np.array([P[a][i], P[b][i]]), "conflict"))
    marks.sort(key=lambda m: m.t_s)
    return marks[:limit]


def closest_mark(trajs, ids, report) -> Mark | None:
    """The closest approach the deconfliction report names (pair, t_s), as flown."""
    pair, t_s = report.get("pair"), report.get("t_s")
    if pair is None or t_s is None:
        return None
    pts = np.array([trajs[k].evaluate([t_s], 0)[0, 0, :3] for k in pair])
    return Mark((ids[pair[0]], ids[pair[1]]), float(t_s), float(report["min_scaled_separation"]), pts, "closest")


def ghost_positions(trajs, t: float) -> np.ndarray:
    """(V, 3) every vehicle at time t of the common start (held at its end point after)."""
    return np.array([tr.evaluate([float(np.clip(t, 0.0, tr.duration))], 0)[0, 0, :3] for tr in trajs])


class FleetPlanView:
    """The scene nodes under /fleet_plan and a "Fleet plan" folder (summary, time
    slider, readout), built into the GUI container open when it is created."""

    def __init__(self, server, params="crazyflie2"):
        self.server = server
        self.params = params
        self.ids: list[str] = []
        self.trajs: list[Trajectory] = []
        self.marks: list[Mark] = []
        self.ghosts: dict[str, object] = {}
        self.routes: dict[str, object] = {}
        gui = server.gui
        self.folder = gui.add_folder("Fleet plan", visible=False)
        with self.folder:
            self.summary = gui.add_markdown("")
            self.slider = gui.add_slider("Fleet time [s]", min=0.0, max=1.0, step=0.05, initial_value=0.0)
            self.slider.on_update(lambda _: self.show_time(self.slider.value))
            self.readout = gui.add_markdown("")
            self.conflicts = gui.add_markdown("")

    def show(self, outcome) -> None:
        """Draw a fleet plan (gcs.ui.planner.FleetOutcome)."""
        self.clear()
        self.ids = [v.id for v in outcome.vehicles]
        self.trajs = [v.trajectory for v in outcome.vehicles]
        scene = self.server.scene
        scene.add_frame(ROOT, show_axes=False)  # the parent: clear() removes it and all below
        for k, v in enumerate(outcome.vehicles):
            color = vehicle_color(k)
            tr = v.trajectory
            pts = tr.evaluate(np.linspace(0.0, tr.duration, max(50, int(tr.duration * PATH_SAMPLES_PER_S))), 0)[0, :, :3]
            self.routes[v.id] = scene.add_line_segments(f"{ROOT}/{v.id}/route", np.stack([pts[:-1], pts[1:]], 1), colors=color, thickness=0.01)
            self.ghosts[v.id] = add_vehicle_marker(scene, f"{ROOT}/{v.id}/ghost", self.params, color=color, opacity=0.6)
            scene.add_label(f"{ROOT}/{v.id}/ghost/label", v.id, position=(0, 0, 0.12))
        self.marks = list(outcome.conflicts) + ([outcome.closest] if outcome.closest is not None else [])
        for n, m in enumerate(self.marks):
            self._draw_mark(n, m)
        self.conflicts.content = self._conflict_text(outcome)
        self.summary.content = outcome.summary
        self.slider.max = round(max(tr.duration for tr in self.trajs), 2)
        self.slider.value = 0.0
        self.folder.visible = True
        self.show_time(0.0)

    def _draw_mark(self, n: int, m: Mark) -> None:
        color = CONFLICT_COLOR if m.kind == "conflict" or m.scaled < 1.0 else CLOSEST_COLOR
        mid = m.points.mean(axis=0)
        scene = self.server.scene
        scene.add_line_segments(f"{ROOT}/marks/{n}/gap", m.points[None], colors=color, thickness=0.02)
        scene.add_icosphere(f"{ROOT}/marks/{n}", radius=0.05, color=color, opacity=0.8, position=tuple(mid))
        scene.add_label(f"{ROOT}/marks/{n}/label", m.text(), position=(0, 0, 0.1))

    @staticmethod
    def _conflict_text(outcome) -> str:
        lines = [f"- {m.text()}" for m in outcome.conflicts]
        head = (f"**{len(outcome.conflicts)} conflict{'s' if len(outcome.conflicts) != 1 else ''}** before deconfliction "
                f"(red){':' if lines else '.'}")
        tail = f"\n\nClosest as flown (orange): {outcome.closest.text()}." if outcome.closest is not None else ""
        return head + ("\n" + "\n".join(lines) if lines else "") + tail

    def show_time(self, t: float) -> None:
        """Every ghost at time t of the common start, in one batch."""
        if not self.trajs:
            return
        pos = ghost_positions(self.trajs, t)
        with self.server.atomic():
            for vid, p in zip(self.ids, pos):
                self.ghosts[vid].position = tuple(float(c) for c in p)
        self.readout.content = f"t = {t:.2f} s · " + " · ".join(
            f"{vid} ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f})" for vid, p in zip(self.ids, pos))

    def ghost_at(self, vid: str) -> np.ndarray:
        return np.asarray(self.ghosts[vid].position, float)

    def clear(self) -> None:
        try:
            self.server.scene.remove_by_name(ROOT)
        except Exception:
            pass
        self.ids, self.trajs, self.marks, self.ghosts, self.routes = [], [], [], {}, {}
        self.folder.visible = False

