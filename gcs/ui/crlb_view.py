"""The UWB CRLB on the page (issue 12): the TOA (or TDOA) bound sqrt(trace(J^-1)) of
gcs.estimation.crlb ((6.42)-(6.50), (C.1)-(C.7)) as a heat map over the room's floor
plan at the mission's flight height, for the mission's anchors (Table 6.1 when it has
none) and the range noise sigma (c sigma = 0.08 m of thesis 6.4, the .uwb_sigma of the
firmware's parameter sets). Each anchor has a gizmo: dragging it redraws the map live;
the Anchor / Position fields move it too. The planned trajectory (the Plan tab's
drawing, at its true height) passes over the map, which lies just below the flight
height. Moved anchors are this view's what-if: the mission file keeps its own until
edited there."""

from __future__ import annotations

import threading

import numpy as np

from gcs.estimation import crlb
from gcs.facts import UWB_RANGE_SIGMA_M

UWB_SIGMA_M = UWB_RANGE_SIGMA_M  # facts.toml [uwb]: the parameter sets' .uwb_sigma, c sigma of thesis 6.4
GRID_STEP_M = 0.1
MAP_BELOW_M = 0.02  # under the flight height, so the trajectory shows over it
# a perceptual ramp (dark blue -> green -> yellow) over the bound divided by the best any
# N anchors give, 3 sigma / sqrt(N) (J = N / (3 sigma^2) I: ranges from every direction):
# 1 is blue, COLOR_SPAN_RATIO and worse yellow (the geometry's dilution of precision)
_STOPS = np.array([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], float)
COLOR_SPAN_RATIO = 2.0
NO_BOUND = (150, 150, 150)  # J singular: no finite bound


def colorize(values: np.ndarray, vmin: float, vmax: float) -> np.ndarray:
    """(H, W) bounds (m, inf where none) -> (H, W, 3) uint8, row 0 at the largest y."""
    v = np.clip((np.nan_to_num(values, nan=np.inf, posinf=np.inf) - vmin) / (vmax - vmin), 0.0, 1.0)
    x = v * (len(_STOPS) - 1)
    i = np.minimum(x.astype(int), len(_STOPS) - 2)
    f = (x - i)[..., None]
    rgb = _STOPS[i] * (1 - f) + _STOPS[i + 1] * f
    rgb[~np.isfinite(values)] = NO_BOUND
    return rgb[::-1].astype(np.uint8)


def room_map(room_lo, room_hi, height: float, anchors, sigma: float, mode: str = "toa", step: float = GRID_STEP_M):
    """(xs, ys, bound (len(ys), len(xs))) over the room's floor plan at `height`."""
    xs = np.arange(room_lo[0] + step / 2, room_hi[0], step)
    ys = np.arange(room_lo[1] + step / 2, room_hi[1], step)
    X, Y = np.meshgrid(xs, ys)
    pts = np.stack([X.ravel(), Y.ravel(), np.full(X.size, height)], axis=1)
    return xs, ys, crlb.rmse_bound(pts, np.asarray(anchors, float), sigma, mode).reshape(X.shape)


class CrlbView:
    def __init__(self, server, state, default_anchors=None):
        self.server = server
        self.state = state
        self.default_anchors = default_anchors
        self._lock = threading.Lock()
        self._anchors: list[dict] = []
        self._source_anchors = None  # the mission's, as last read
        self._gizmos = []
        self._build()
        state.subscribe(self._mission_changed)
        self._mission_changed()

    def _build(self) -> None:
        gui = self.server.gui
        with gui.add_folder("UWB CRLB"):
            self.show = gui.add_checkbox("Show CRLB map", initial_value=True)
            self.mode = gui.add_dropdown("CRLB mode", options=list(crlb.MODES), initial_value="toa")
            self.sigma = gui.add_number("Range sigma [m]", initial_value=UWB_SIGMA_M, min=0.001, max=5.0, step=0.005)
            self.anchor_pick = gui.add_dropdown("Anchor", options=["-"], initial_value="-")
            self.anchor_pos = gui.add_vector3("Anchor position [m]", initial_value=(0.0, 0.0, 0.0), step=0.05)
            self.summary = gui.add_markdown("")
        for h in (self.show, self.mode, self.sigma):
            h.on_update(lambda _e: self.redraw())
        self.anchor_pick.on_update(lambda _e: self._show_picked())
        self.anchor_pos.on_update(lambda _e: self._field_moved())

    # ---- anchors ----
    def _mission_anchors(self, doc) -> list[dict]:
        if doc.get("anchors"):
            return [{"id": a["id"], "position": list(map(float, a["position"]))} for a in doc["anchors"]]
        if self.default_anchors is not None:
            return [{"id": f"A{i + 1}", "position": list(map(float, p))} for i, p in enumerate(self.default_anchors)]
        from gcs.estimation.anchors import table_6_1

        return table_6_1()

    def _mission_changed(self) -> None:
        doc = self.state.doc
        anchors = self._mission_anchors(doc)
        if anchors != self._source_anchors:  # a new mission (or its anchors edited): take them
            self._source_anchors = anchors
            with self._lock:
                self._anchors = [dict(a, position=list(a["position"])) for a in anchors]
            self._draw_anchors()
        self.redraw()

    def anchors(self) -> list[dict]:
        with self._lock:
            return [dict(a, position=list(a["position"])) for a in self._anchors]

    def move_anchor(self, index: int, position) -> None:
        with self._lock:
            self._anchors[index]["position"] = [float(v) for v in position]
        self.redraw()

    def _draw_anchors(self) -> None:
        scene = self.server.scene
        for g in self._gizmos:
            g.remove()
        self._gizmos = []
        for i, a in enumerate(self.anchors()):
            g = scene.add_transform_controls(f"/crlb/anchors/{i}", scale=0.25, disable_rotations=True,
                                             position=tuple(a["position"]))
            scene.add_box(f"/crlb/anchors/{i}/box", color=(90, 60, 160), dimensions=(0.08, 0.08, 0.08))
            scene.add_label(f"/crlb/anchors/{i}/label", f"UWB {a['id']}", position=(0, 0, 0.08))
            g.on_update(lambda _e, i=i, g=g: self.move_anchor(i, g.position))  # live while dragged
            self._gizmos.append(g)
        ids = [a["id"] for a in self.anchors()]
        self.anchor_pick.options = ids or ["-"]
        self.anchor_pick.value = ids[0] if ids else "-"
        self._show_picked()

    def _picked(self) -> int | None:
        ids = [a["id"] for a in self.anchors()]
        return ids.index(self.anchor_pick.value) if self.anchor_pick.value in ids else None

    def _show_picked(self) -> None:
        i = self._picked()
        if i is not None:
            self.anchor_pos.value = tuple(self.anchors()[i]["position"])

    def _field_moved(self) -> None:
        i = self._picked()
        if i is None or list(self.anchor_pos.value) == self.anchors()[i]["position"]:
            return
        self._gizmos[i].position = tuple(float(v) for v in self.anchor_pos.value)
        self.move_anchor(i, self.anchor_pos.value)

    # ---- the map ----
    def redraw(self) -> None:
        doc = self.state.doc
        lo, hi = np.array(doc["room"]["min"], float), np.array(doc["room"]["max"], float)
        height = float(doc.get("flight_height", 1.0)) + float(np.array(doc.get("start", [0, 0, 0]), float)[2])
        anchors = self.anchors()
        sigma, mode = float(self.sigma.value), str(self.mode.value)
        if not self.show.value or not anchors:
            self.server.scene.add_frame("/crlb/map", show_axes=False)  # replaces the image
            self.summary.content = "CRLB map hidden" if not self.show.value else "No anchors"
            return
        xs, ys, b = room_map(lo, hi, height, [a["position"] for a in anchors], sigma, mode)
        best = 3.0 * sigma / np.sqrt(len(anchors))
        img = colorize(b, best, COLOR_SPAN_RATIO * best)
        size = hi[:2] - lo[:2]
        self.server.scene.add_image("/crlb/map", img, float(size[0]), float(size[1]), format="png",
                                    position=(float((lo[0] + hi[0]) / 2), float((lo[1] + hi[1]) / 2),
                                              height - MAP_BELOW_M), cast_shadow=False, receive_shadow=False)
        finite = b[np.isfinite(b)]
        stats = (f"min {finite.min():.3f} m, mean {finite.mean():.3f} m, max {finite.max():.3f} m"
                 if finite.size else "no finite bound")
        self.summary.content = (f"CRLB ({mode.upper()}, sigma {sigma:g} m) at z = {height:.2f} m: {stats} · "
                                f"{len(anchors)} anchors · colour {best:.3f} m (blue: the best {len(anchors)} "
                                f"anchors give) to {COLOR_SPAN_RATIO * best:.3f} m (yellow), grey: no bound")
