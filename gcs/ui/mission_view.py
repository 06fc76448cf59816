"""Draws the mission in the 3D scene: room, floor grid, axes, start/home, obstacles
(with their inflated safety margin), jobs as spheres coloured by priority with their
ids and, after planning, their order (after a fleet plan: coloured by the vehicle that
flies them, labelled with it). Redrawn on every change of the mission."""

from __future__ import annotations

from typing import Callable

import numpy as np

PRIORITY_COLORS = [(230, 57, 70), (244, 162, 97), (42, 157, 143), (69, 123, 157), (131, 56, 236)]
JOB_RADIUS = 0.06


def priority_color(priority: int) -> tuple[int, int, int]:
    return PRIORITY_COLORS[(int(priority) - 1) % len(PRIORITY_COLORS)]


class MissionView:
    def __init__(self, server, on_select_job: Callable[[str], None], on_select_box: Callable[[str], None]):
        self.server = server
        self.on_select_job = on_select_job
        self.on_select_box = on_select_box
        self._drawn: set[str] = set()
        self.order: list[str] = []
        # a fleet plan: job id -> the colour of the vehicle that flies it, and its label
        # ("J03 cf1 #2"); empty: colour by priority, label by the single plan's order
        self.job_colors: dict[str, tuple] = {}
        self.job_labels: dict[str, str] = {}
        self.margin = 0.05

    def _add(self, handle):
        self._drawn.add(handle.name)
        return handle

    def clear(self) -> None:
        for name in list(self._drawn):
            try:
                self.server.scene.remove_by_name(name)
            except Exception:
                pass
        self._drawn.clear()

    def draw(self, doc: dict) -> None:
        scene = self.server.scene
        self.clear()
        lo, hi = np.array(doc["room"]["min"], float), np.array(doc["room"]["max"], float)
        size, centre = hi - lo, (lo + hi) / 2
        self._add(scene.add_line_segments("/mission/room", box_edges(lo, hi), colors=(120, 120, 120), thickness=0.006))
        self._add(scene.add_grid("/mission/floor", width=float(size[0]), height=float(size[1]), cell_size=0.25, section_size=1.0,
                                 position=(float(centre[0]), float(centre[1]), float(lo[2]))))
        start = np.array(doc["start"], float)
        self._add(scene.add_cylinder("/mission/start", radius=0.08, height=0.02, color=(30, 30, 30),
                                     position=tuple(start + [0, 0, 0.01]), wxyz=(np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0)))
        self._add(scene.add_label("/mission/start/label", "start / home" if doc.get("return_home") else "start", position=(0, 0, 0.08)))
        radius = float(doc.get("vehicle", {}).get("radius", 0.1))
        for o in doc["obstacles"]:
            bmin, bmax = np.array(o["min"], float), np.array(o["max"], float)
            h = self._add(scene.add_box(f"/mission/obstacles/{o['id']}", color=(110, 110, 130), dimensions=tuple(bmax - bmin),
                                        position=tuple((bmin + bmax) / 2), opacity=0.85))
            h.on_click(lambda _e, box_id=o["id"]: self.on_select_box(box_id))
            pad = radius + self.margin
            self._add(scene.add_line_segments(f"/mission/obstacles/{o['id']}-margin", box_edges(bmin - pad, bmax + pad),
                                              colors=(200, 80, 80), thickness=0.003))
            self._add(scene.add_label(f"/mission/obstacles/{o['id']}/label", o["id"], position=(0, 0, float(bmax[2] - bmin[2]) / 2 + 0.05)))
        rank = {job_id: i + 1 for i, job_id in enumerate(self.order)}
        for j in doc["jobs"]:
            pos = tuple(float(v) for v in j["position"])
            color = self.job_colors.get(j["id"]) or priority_color(j.get("priority", 1))
            h = self._add(scene.add_icosphere(f"/mission/jobs/{j['id']}", radius=JOB_RADIUS, color=color, position=pos))
            h.on_click(lambda _e, job_id=j["id"]: self.on_select_job(job_id))
            text = self.job_labels.get(j["id"]) or (j["id"] if j["id"] not in rank else f"{j['id']} #{rank[j['id']]}")
            self._add(scene.add_label(f"/mission/jobs/{j['id']}/label", text, position=(0, 0, JOB_RADIUS + 0.05)))
            # a thin stem to the floor shows the height
            self._add(scene.add_line_segments(f"/mission/jobs/{j['id']}/stem", np.array([[[0, 0, 0], [0, 0, lo[2] - pos[2]]]]),
                                              colors=(150, 150, 150), thickness=0.004))


def box_edges(lo, hi) -> np.ndarray:
    """The 12 edges of an axis-aligned box as (12, 2, 3) segments."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    corners = np.array([[hi[i] if (k >> i) & 1 else lo[i] for i in range(3)] for k in range(8)])
    edges = [(a, a | (1 << i)) for a in range(8) for i in range(3) if not (a >> i) & 1]
    return np.array([[corners[a], corners[b]] for a, b in edges])


def ray_plane_point(origin, direction, height: float):
    """Where a click ray meets the horizontal plane z = height, or None (parallel or
    behind the camera)."""
    o, d = np.asarray(origin, float), np.asarray(direction, float)
    if abs(d[2]) < 1e-9:
        return None
    t = (height - o[2]) / d[2]
    return None if t <= 0 else o + t * d
