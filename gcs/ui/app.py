"""The web UI of `gcs serve`: one page, three tabs (Mission, Plan, Fleet), shared by
every browser tab that opens it (the scene and panels live on the server)."""

from __future__ import annotations

from pathlib import Path

import viser

from gcs.model import get_params
from gcs.ui.mission_panel import MissionPanel
from gcs.ui.mission_state import MissionState
from gcs.ui.plan_panel import PlanPanel


class GcsApp:
    def __init__(self, server: viser.ViserServer, state: MissionState, missions_dir: Path, params="crazyflie2",
                 trajectories: dict[str, Path] | None = None, fleet=None, homes=None, clock=None, logs_dir=None,
                 anchors=None):
        self.server = server
        self.params = get_params(params)
        server.gui.configure_theme(control_width="large", dark_mode=False)
        server.scene.set_up_direction("+z")
        server.initial_camera.position = (3.6, -4.4, 4.0)
        server.initial_camera.look_at = (0.0, 0.0, 0.0)
        server.scene.add_frame("/world", axes_length=0.3, axes_radius=0.008)
        self.status = server.gui.add_markdown("**Connected** to gcs")
        tabs = server.gui.add_tab_group()
        self.plan_panel = None
        with tabs.add_tab("Mission", viser.Icon.MAP_PIN):
            self.mission = MissionPanel(server, state, missions_dir, on_change=self._mission_changed)
            from gcs.ui.crlb_view import CrlbView
            from gcs.ui.mocap_view import MocapView

            self.crlb = CrlbView(server, state, default_anchors=anchors)  # draws the anchors too
            self.mocap_view = MocapView(server, state)
        with tabs.add_tab("Plan", viser.Icon.ROUTE):
            self.plan_panel = PlanPanel(server, state, self.params, trajectories, on_planned=self._planned)
        self.fleet_panel = None
        if fleet is not None:
            from gcs.ui.fleet_panel import FleetPanel

            def mission_start():
                return state.doc["start"]

            with tabs.add_tab("Fleet", viser.Icon.DRONE):
                self.fleet_panel = FleetPanel(server, fleet, self.plan_panel, homes, clock, logs_dir, mission_start)

        self.replay_panel = None
        if logs_dir is not None:
            from gcs.ui.replay_panel import ReplayPanel

            with tabs.add_tab("Replay", viser.Icon.PLAYER_PLAY):
                self.replay_panel = ReplayPanel(server, logs_dir)
            if self.fleet_panel is not None:
                self.fleet_panel.on_log_closed = self._log_written

    def _log_written(self, path) -> None:
        self.replay_panel.files.refresh()
        self.replay_panel.files.name = Path(path).name

    def _mission_changed(self) -> None:
        if self.plan_panel is not None:
            self.plan_panel.invalidate()
        self.mission.view.order = []
        self.mission.view.job_colors, self.mission.view.job_labels = {}, {}

    def _planned(self, order: list[str], job_colors=None, job_labels=None) -> None:
        self.mission.set_order(order, job_colors, job_labels)
