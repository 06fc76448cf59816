"""The mission being edited in the browser: a version-1 mission document with
validated edits, an undo stack, and save/load through `gcs.mission` (atomic writes;
a file that does not load leaves the current mission as it was).

Every tab of the page edits the same document (one per server), and views
subscribe to changes. Edits that would break the mission (a job outside the room or
inside an obstacle, a box with min >= max) raise InputError naming the job or box,
and change nothing.
"""

from __future__ import annotations

import copy
import re
import threading
from pathlib import Path
from typing import Callable

import numpy as np

from gcs import mission as mission_io
from gcs.errors import InputError

UNDO_DEPTH = 100
_JOB_ID = re.compile(r"^J(\d+)$")
_BOX_ID = re.compile(r"^O(\d+)$")


def empty_mission_doc() -> dict:
    return {
        "version": 1,
        "name": "new mission",
        "room": {"min": [-2.0, -2.0, 0.0], "max": [2.0, 2.0, 2.0]},
        "start": [0.0, 0.0, 0.0],
        "return_home": True,
        "flight_height": 1.0,
        "jobs": [],
        "obstacles": [],
        "vehicle": {"params": "crazyflie2", "radius": 0.1, "max_speed": 1.0, "max_acceleration": 3.0},
    }


def _next_id(existing, pattern, prefix) -> str:
    numbers = [int(m.group(1)) for m in (pattern.match(i) for i in existing) if m]
    return f"{prefix}{max(numbers, default=0) + 1}"


class MissionState:
    def __init__(self, doc: dict | None = None, source: str = "new mission"):
        self._lock = threading.RLock()
        self._doc = copy.deepcopy(doc) if doc is not None else empty_mission_doc()
        self._undo: list[dict] = []
        self._listeners: list[Callable[[], None]] = []
        self.source = source

    # ---- reading ----
    @property
    def doc(self) -> dict:
        with self._lock:
            return copy.deepcopy(self._doc)

    def jobs(self) -> list[dict]:
        return self.doc["jobs"]

    def obstacles(self) -> list[dict]:
        return self.doc["obstacles"]

    def mission(self):
        """The validated `gcs.mission.Mission` (InputError naming the field if not)."""
        doc = self.doc
        if not doc["jobs"]:
            raise InputError(f"{self.source}: jobs: the mission has no jobs yet (click the floor to add one)")
        return mission_io.from_dict(doc, self.source)

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    # ---- subscriptions ----
    def subscribe(self, fn: Callable[[], None]) -> None:
        self._listeners.append(fn)

    def _changed(self) -> None:
        for fn in list(self._listeners):
            fn()

    # ---- edits ----
    def _edit(self, change: Callable[[dict], None]) -> None:
        """Apply `change` to a copy, validate it, then commit and remember the old one.
        The listeners run after the lock is released: a view that takes its own lock
        in them never waits on this one while another thread holds both the other way."""
        with self._lock:
            new = copy.deepcopy(self._doc)
            change(new)
            self._validate(new)
            self._undo.append(self._doc)
            del self._undo[:-UNDO_DEPTH]
            self._doc = new
        self._changed()

    def _validate(self, doc: dict) -> None:
        if doc["jobs"]:
            mission_io.from_dict(doc, self.source)
        else:  # the loader insists on jobs; check the rest with a placeholder job
            probe = copy.deepcopy(doc)
            room_lo = np.array(doc["room"]["min"], float)
            room_hi = np.array(doc["room"]["max"], float)
            probe["jobs"] = [{"id": "_probe", "position": ((room_lo + room_hi) / 2).tolist()}]
            probe["obstacles"] = []
            mission_io.from_dict(probe, self.source)
            for i, o in enumerate(doc["obstacles"]):
                mission_io._box(self.source, f"obstacles[{i}]", o)

    def _job_index(self, doc, job_id) -> int:
        for i, j in enumerate(doc["jobs"]):
            if j["id"] == job_id:
                return i
        raise InputError(f"{self.source}: no job {job_id!r}")

    def _box_index(self, doc, box_id) -> int:
        for i, o in enumerate(doc["obstacles"]):
            if o.get("id") == box_id:
                return i
        raise InputError(f"{self.source}: no obstacle {box_id!r}")

    def add_job(self, position, priority: int = 1, dwell: float = 0.0) -> str:
        """A new job J<n>, numbered after the highest J<n> in the mission."""
        pos, made = [float(v) for v in position], []

        def change(d):  # numbered inside the edit, so two adds never share a number
            made.append(_next_id([j["id"] for j in d["jobs"]], _JOB_ID, "J"))
            d["jobs"].append({"id": made[-1], "position": pos, "priority": int(priority), "dwell": float(dwell)})

        self._edit(change)
        return made[-1]

    def update_job(self, job_id: str, position=None, priority=None, dwell=None) -> None:
        def change(d):
            j = d["jobs"][self._job_index(d, job_id)]
            if position is not None:
                j["position"] = [float(v) for v in position]
            if priority is not None:
                j["priority"] = int(priority)
            if dwell is not None:
                j["dwell"] = float(dwell)

        self._edit(change)

    def delete_job(self, job_id: str) -> None:
        self._edit(lambda d: d["jobs"].pop(self._job_index(d, job_id)))

    def add_obstacle(self, center, size) -> str:
        c, s = np.asarray(center, float), np.abs(np.asarray(size, float))
        made = []

        def change(d):
            made.append(_next_id([o.get("id", "") for o in d["obstacles"]], _BOX_ID, "O"))
            d["obstacles"].append({"id": made[-1], "type": "box", "min": (c - s / 2).tolist(), "max": (c + s / 2).tolist()})

        self._edit(change)
        return made[-1]

    def free_spot_for_box(self, size, clearance: float = 0.2):
        """A centre on the floor where a new box of `size` keeps `clearance` plus the
        vehicle radius from the start, the take-off point, the jobs and other boxes:
        the free grid point nearest the room centre, or None."""
        doc = self.doc
        lo, hi = np.array(doc["room"]["min"], float), np.array(doc["room"]["max"], float)
        size = np.abs(np.asarray(size, float))
        pad = clearance + float(doc.get("vehicle", {}).get("radius", 0.1))
        start = np.array(doc["start"], float)
        keep = [start, start + [0, 0, float(doc.get("flight_height", 1.0))]] + [np.array(j["position"], float) for j in doc["jobs"]]
        boxes = [(np.array(o["min"], float), np.array(o["max"], float)) for o in doc["obstacles"]]
        xs = np.arange(lo[0] + size[0] / 2 + pad, hi[0] - size[0] / 2 - pad + 1e-9, 0.1)
        ys = np.arange(lo[1] + size[1] / 2 + pad, hi[1] - size[1] / 2 - pad + 1e-9, 0.1)
        centre = (lo + hi) / 2
        candidates = sorted(((x, y) for x in xs for y in ys), key=lambda c: (c[0] - centre[0]) ** 2 + (c[1] - centre[1]) ** 2)
        for x, y in candidates:
            c = np.array([x, y, lo[2] + size[2] / 2])
            bmin, bmax = c - size / 2 - pad, c + size / 2 + pad
            if any(np.all((p >= bmin) & (p <= bmax)) for p in keep):
                continue
            if any(np.all(bmin < omax) and np.all(omin < bmax) for omin, omax in boxes):
                continue
            return c
        return None

    def update_obstacle(self, box_id: str, center=None, size=None) -> None:
        def change(d):
            o = d["obstacles"][self._box_index(d, box_id)]
            lo, hi = np.array(o["min"], float), np.array(o["max"], float)
            c = (lo + hi) / 2 if center is None else np.asarray(center, float)
            s = hi - lo if size is None else np.abs(np.asarray(size, float))
            o["min"], o["max"] = (c - s / 2).tolist(), (c + s / 2).tolist()

        self._edit(change)

    def delete_obstacle(self, box_id: str) -> None:
        self._edit(lambda d: d["obstacles"].pop(self._box_index(d, box_id)))

    def set_field(self, key: str, value) -> None:
        """A top-level field: name, start, return_home, flight_height."""
        if key not in ("name", "start", "return_home", "flight_height"):
            raise InputError(f"{self.source}: {key}: not editable here")
        self._edit(lambda d: d.__setitem__(key, value))

    def undo(self) -> bool:
        with self._lock:
            if not self._undo:
                return False
            self._doc = self._undo.pop()
        self._changed()
        return True

    # ---- files ----
    def load(self, path) -> None:
        """Replace the mission by a file; on any error the current mission stays."""
        m = mission_io.load(path)  # raises InputError naming the file and field
        with self._lock:
            self._undo.append(self._doc)
            self._doc = mission_io.to_dict(m)
            self.source = str(Path(path).name)
        self._changed()

    def save(self, path) -> None:
        """Write the mission (atomically); the mission is then that file's."""
        mission_io.save(path, self.mission())
        self.source = str(Path(path).name)
