"""The Mission tab: build a mission by clicking. Click the floor (with "Add jobs by
clicking" on) to add a job at the chosen height; click a job or an obstacle to select
it, edit its fields, drag it with the gizmo, or delete it; Undo; Save and Load files
on the server; a table of the jobs."""

from __future__ import annotations

import html
import logging
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from gcs.errors import InputError
from gcs.ui.file_picker import FilePicker
from gcs.ui.mission_state import MissionState
from gcs.ui.mission_view import MissionView, ray_plane_point
from gcs.ui.notify import notify

_log = logging.getLogger(__name__)
FILES_REFRESH_S = 3.0  # how often the missions directory is listed again (a file saved elsewhere shows)


class MissionPanel:
    def __init__(self, server, state: MissionState, missions_dir: Path, on_change=None):
        self.server = server
        self.state = state
        self.missions_dir = missions_dir
        self.on_change = on_change
        self.selected_job: str | None = None
        self.selected_box: str | None = None
        self.view = MissionView(server, self.select_job, self.select_box)
        self._gizmo = None
        self._sync_lock = threading.Lock()
        self._edits = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ui-mission-edit")
        self._build()
        state.subscribe(self._refresh)
        server.scene.on_click()(self._on_scene_click)
        self._refresh(clear_order=False)
        self._stop = threading.Event()
        threading.Thread(target=self._watch_files, name="ui-mission-files", daemon=True).start()

    def close(self) -> None:
        """Stops watching the missions directory and applying edits."""
        self._stop.set()
        self._edits.shutdown(wait=False)

    def _watch_files(self) -> None:
        """The file list again every FILES_REFRESH_S, until close(); a failed listing
        (the directory gone, a permission) is logged once and tried again."""
        last = None
        while not self._stop.wait(FILES_REFRESH_S):
            try:
                self.files.refresh()
                last = None
            except Exception as exc:
                if str(exc) != last:
                    _log.warning("missions directory %s: %s", self.missions_dir, exc)
                last = str(exc)

    # ---- layout ----
    def _build(self) -> None:
        gui = self.server.gui
        self.title = gui.add_markdown("")
        with gui.add_folder("Files"):
            source = self.state.source
            self.files = FilePicker(gui, self.missions_dir, "*.json", "File", "Missions",
                                    f"a file name in {self.missions_dir}: Save writes it, Load reads it",
                                    initial=source if source.endswith(".json") else "mission.json")
            self.save_button = gui.add_button("Save")
            self.save_button.on_click(lambda e: self._save(e.client))
            self.load_button = gui.add_button("Load")
            self.load_button.on_click(lambda e: self._load(e.client))
        with gui.add_folder("Edit"):
            self.add_mode = gui.add_checkbox("Add jobs by clicking", initial_value=True,
                                             hint="click the floor: a job appears at the job height above that point")
            self.new_height = gui.add_number("Job height [m]", initial_value=1.0, min=0.0, max=10.0, step=0.05)
            self.new_priority = gui.add_number("New job priority", initial_value=1, min=1, max=9, step=1)
            self.new_dwell = gui.add_number("New job dwell [s]", initial_value=0.0, min=0.0, max=60.0, step=0.5)
            self.undo_button = gui.add_button("Undo")
            self.undo_button.on_click(lambda e: self._undo(e.client))
            self.add_box_button = gui.add_button("Add obstacle")
            self.add_box_button.on_click(lambda e: self._add_box(e.client))
        with gui.add_folder("Selected"):
            self.sel_label = gui.add_markdown("Nothing selected: click a job or an obstacle.")
            self.sel_priority = gui.add_number("Priority", initial_value=1, min=1, max=9, step=1, visible=False)
            self.sel_dwell = gui.add_number("Dwell [s]", initial_value=0.0, min=0.0, max=600.0, step=0.5, visible=False)
            self.sel_height = gui.add_number("Height [m]", initial_value=1.0, min=0.0, max=10.0, step=0.05, visible=False)
            self.sel_size = gui.add_vector3("Size [m]", initial_value=(0.5, 0.5, 0.5), step=0.05, visible=False)
            self.sel_delete = gui.add_button("Delete", color="red", visible=False)
            for field, key in ((self.sel_priority, "priority"), (self.sel_dwell, "dwell"),
                               (self.sel_height, "height"), (self.sel_size, "size")):
                field.on_update(self._edit_handler(key))
            self.sel_delete.on_click(lambda e: self._delete_selected(e.client))
        self.table = gui.add_html("")

    # ---- helpers ----
    def _try(self, client, title, fn):
        try:
            fn()
            return True
        except InputError as exc:
            notify(self.server, title, str(exc), client=client)
            return False

    @property
    def order(self) -> dict[str, int]:
        """Job id -> place in the planned order (empty until planned); the view holds it."""
        return {job_id: i + 1 for i, job_id in enumerate(self.view.order)}

    def set_order(self, order: list[str], job_colors=None, job_labels=None) -> None:
        """The planned order; a fleet plan also colours and labels each job by its vehicle."""
        self.view.order = list(order)
        self.view.job_colors = dict(job_colors or {})
        self.view.job_labels = dict(job_labels or {})
        self._refresh(clear_order=False)

    # ---- events ----
    def _on_scene_click(self, event) -> None:
        if not self.add_mode.value:
            return
        p = ray_plane_point(event.ray_origin, event.ray_direction, 0.0)
        if p is None:
            return
        p[2] = float(self.new_height.value)
        room = self.state.doc["room"]
        lo, hi = np.array(room["min"], float), np.array(room["max"], float)
        if np.any(p < lo) or np.any(p > hi):
            notify(self.server, "Job not added", f"The click at ({p[0]:.2f}, {p[1]:.2f}) m, height {p[2]:.2f} m, is outside "
                   f"the room ({lo[0]:g}..{hi[0]:g}, {lo[1]:g}..{hi[1]:g}, {lo[2]:g}..{hi[2]:g}) m.", client=event.client)
            return
        # a click on an existing job selects it instead of stacking a new one
        for j in self.state.jobs():
            if np.linalg.norm(np.array(j["position"][:2]) - p[:2]) < 0.08:
                self.select_job(j["id"])
                return
        self._try(event.client, "Job not added",
                  lambda: self.select_job(self.state.add_job(p, int(self.new_priority.value), float(self.new_dwell.value))))

    def _save(self, client) -> None:
        name = self.files.name
        if not name.endswith(".json"):
            name += ".json"
        if (self.missions_dir / name).exists() and name != self.state.source:
            self._confirm_replace(client, name)  # another mission has that name: ask first
            return
        self._write(client, name)

    def _write(self, client, name: str) -> None:
        if self._try(client, "Mission not saved", lambda: self.state.save(self.missions_dir / name)):
            notify(self.server, "Saved", f"{name} in {self.missions_dir}", color="green", client=client)
            self.files.refresh()
            self._refresh(clear_order=False)  # the title shows the file it now is

    def _confirm_replace(self, client, name: str) -> None:
        """A dialog in the tab that pressed Save: replace the other mission, or not."""
        gui = (client or self.server).gui
        with gui.add_modal(f"Replace {name}?") as modal:
            gui.add_markdown(f"**{html.escape(name)}** in {html.escape(str(self.missions_dir))} holds another "
                             "mission. Replace it with this one?")
            replace = gui.add_button("Replace", color="red")
            cancel = gui.add_button("Cancel")

        def do_replace(event):
            modal.close()
            self._write(event.client, name)

        replace.on_click(do_replace)
        cancel.on_click(lambda _: modal.close())

    def _load(self, client) -> None:
        path = self.files.path
        if self._try(client, "Mission did not load", lambda: self.state.load(path)):
            self.select_job(None)

    def _undo(self, client) -> None:
        if not self.state.undo():
            notify(self.server, "Nothing to undo", "No edits since the mission was opened.", color="gray", client=client)

    def _add_box(self, client) -> None:
        size = [0.4, 0.4, 0.6]
        centre = self.state.free_spot_for_box(size)
        if centre is None:
            notify(self.server, "Obstacle not added", "No free place on the floor for a 0.4 x 0.4 x 0.6 m box.", client=client)
            return
        self._try(client, "Obstacle not added", lambda: self.select_box(self.state.add_obstacle(centre, size)))

    # ---- selection ----
    def select_job(self, job_id) -> None:
        self.selected_job, self.selected_box = job_id, None
        self._sync_selection()

    def select_box(self, box_id) -> None:
        self.selected_job, self.selected_box = None, box_id
        self._sync_selection()

    def _selected_item(self):
        doc = self.state.doc
        if self.selected_job:
            return next((j for j in doc["jobs"] if j["id"] == self.selected_job), None)
        if self.selected_box:
            return next((o for o in doc["obstacles"] if o["id"] == self.selected_box), None)
        return None

    def _sync_selection(self) -> None:
        """The selection's fields from the mission. One at a time: two refreshes of
        different threads must not interleave an older reading over a newer one."""
        with self._sync_lock:
            self._sync_selection_locked()

    def _sync_selection_locked(self) -> None:
        item = self._selected_item()
        is_job, is_box = item is not None and self.selected_job is not None, item is not None and self.selected_box is not None
        for f in (self.sel_priority, self.sel_dwell, self.sel_height):
            f.visible = is_job
        self.sel_size.visible = is_box
        self.sel_delete.visible = item is not None
        if is_job:
            self.sel_label.content = f"Job **{item['id']}**" + (f", order #{self.order[item['id']]}" if item["id"] in self.order else "")
            self.sel_priority.value = int(item.get("priority", 1))
            self.sel_dwell.value = float(item.get("dwell", 0.0))
            self.sel_height.value = float(item["position"][2])
            self._place_gizmo(item["position"])
        elif is_box:
            lo, hi = np.array(item["min"]), np.array(item["max"])
            self.sel_label.content = f"Obstacle **{item['id']}**"
            self.sel_size.value = tuple(float(v) for v in hi - lo)
            self._place_gizmo((lo + hi) / 2)
        else:
            self.sel_label.content = "Nothing selected: click a job or an obstacle."
            self._place_gizmo(None)

    def _place_gizmo(self, position) -> None:
        if self._gizmo is not None:
            self._gizmo.remove()
            self._gizmo = None
        if position is None:
            return
        g = self.server.scene.add_transform_controls("/mission/gizmo", scale=0.35, disable_rotations=True,
                                                     position=tuple(float(v) for v in position))
        g.on_drag_end(lambda e: self._gizmo_moved(e.client, np.array(g.position)))
        self._gizmo = g

    def _gizmo_moved(self, client, position) -> None:
        if self.selected_job:
            ok = self._try(client, "Job not moved", lambda: self.state.update_job(self.selected_job, position=position))
        elif self.selected_box:
            ok = self._try(client, "Obstacle not moved", lambda: self.state.update_obstacle(self.selected_box, center=position))
        else:
            return
        if not ok:
            self._sync_selection()  # put the gizmo back

    def _edit_handler(self, key: str):
        """The on_update of one field of the selection. It runs on viser's event loop
        right after viser stored the typed value, and reads it there: viser runs plain
        callbacks in a thread pool, where the refresh that another field's edit caused
        could already have written the field back to the mission's old value (fields
        typed quickly one after another lost edits so). The edit itself runs on one
        worker thread, in the order typed, and changes only that one field. viser
        also calls it for the panel's own writes (no client): those are not edits."""
        async def on_edit(event) -> None:
            if event.client_id is not None:
                self._edits.submit(self._apply_selected, event.client, key, event.target.value)

        return on_edit

    def _apply_selected(self, client, key: str, value) -> None:
        item = self._selected_item()
        if item is None:
            return
        if self.selected_job and key in ("priority", "dwell", "height"):
            if key == "height":
                change = {"position": [*item["position"][:2], float(value)]}
            else:
                change = {key: int(value) if key == "priority" else float(value)}
            if all(item.get(k) == v for k, v in change.items()):
                return  # nothing changes: no undo step
            ok = self._try(client, f"Job {self.selected_job} not changed",
                           lambda: self.state.update_job(self.selected_job, **change))
        elif self.selected_box and key == "size":
            if np.allclose(np.asarray(item["max"]) - np.asarray(item["min"]), np.abs(np.asarray(value, float)), atol=1e-9):
                return
            ok = self._try(client, f"Obstacle {self.selected_box} not changed",
                           lambda: self.state.update_obstacle(self.selected_box, size=value))
        else:
            return
        if not ok:
            self._sync_selection()

    def _delete_selected(self, client) -> None:
        if self.selected_job:
            self._try(client, "Job not deleted", lambda: self.state.delete_job(self.selected_job))
        elif self.selected_box:
            self._try(client, "Obstacle not deleted", lambda: self.state.delete_obstacle(self.selected_box))
        self.select_job(None)

    # ---- redraw ----
    def _refresh(self, clear_order: bool = True) -> None:
        doc = self.state.doc
        if clear_order and self.on_change is not None:
            self.on_change()
        self.title.content = f"**{html.escape(doc.get('name') or self.state.source)}** ({html.escape(self.state.source)}): " \
                             f"{len(doc['jobs'])} jobs, {len(doc['obstacles'])} obstacles"
        self.view.draw(doc)
        self.table.content = job_table_html(doc["jobs"], self.order)
        if self._selected_item() is None:
            self.selected_job = self.selected_box = None
        self._sync_selection()


def job_table_html(jobs: list[dict], order: dict[str, int]) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(j['id'])}</td><td>{j['position'][0]:.2f}, {j['position'][1]:.2f}, {j['position'][2]:.2f}</td>"
        f"<td>{j.get('priority', 1)}</td><td>{j.get('dwell', 0.0):g}</td><td>{order.get(j['id'], '')}</td></tr>"
        for j in jobs
    )
    style = "width:100%;border-collapse:collapse;font-size:0.8em"
    head = "<tr><th align=left>id</th><th align=left>position [m]</th><th>priority</th><th>dwell [s]</th><th>order</th></tr>"
    return f"<table class='gcs-jobs' style='{style}'>{head}{rows or '<tr><td colspan=5>No jobs yet: click the floor.</td></tr>'}</table>"
