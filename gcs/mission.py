"""Mission files, version 1 (contract in ARCHITECTURE.md): load, validate, save.

A mission is a room, a start, jobs (points with a priority class and a dwell time),
box obstacles and the vehicle's parameter set and limits. Every error names the file
and the path of the bad field, e.g. ``demo.json: jobs[3].position: expected 3 numbers``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gcs.atomic import write_text_atomic
from gcs.errors import InputError

VERSION = 1
DEFAULT_RADIUS = 0.1
DEFAULT_MAX_SPEED = 1.0
DEFAULT_MAX_ACCELERATION = 3.0


@dataclass
class Box:
    min: np.ndarray
    max: np.ndarray
    id: str = ""

    def contains(self, p, pad: float = 0.0, strict: bool = True) -> bool:
        p = np.asarray(p, float)
        lo, hi = self.min - pad, self.max + pad
        if strict:
            return bool(np.all(p > lo) and np.all(p < hi))
        return bool(np.all(p >= lo) and np.all(p <= hi))

    def inflated(self, pad: float) -> "Box":
        return Box(self.min - pad, self.max + pad, self.id)


@dataclass
class Job:
    id: str
    position: np.ndarray
    priority: int = 1
    dwell: float = 0.0


@dataclass
class Vehicle:
    params: str = "crazyflie2"
    radius: float = DEFAULT_RADIUS
    max_speed: float = DEFAULT_MAX_SPEED
    max_acceleration: float = DEFAULT_MAX_ACCELERATION


@dataclass
class Mission:
    room: Box
    start: np.ndarray
    jobs: list[Job]
    obstacles: list[Box] = field(default_factory=list)
    vehicle: Vehicle = field(default_factory=Vehicle)
    name: str = ""
    return_home: bool = False
    flight_height: float = 1.0
    source: str = "<mission>"

    @property
    def takeoff_point(self) -> np.ndarray:
        """Where the vehicle is after the initial climb (contract: `flight_height` above `start`)."""
        return self.start + np.array([0.0, 0.0, self.flight_height])

    def job(self, job_id: str) -> Job:
        for j in self.jobs:
            if j.id == job_id:
                return j
        raise KeyError(job_id)


# ---------------------------------------------------------------- parsing helpers


def _err(src: str, path: str, msg: str) -> InputError:
    return InputError(f"{src}: {path}: {msg}")


def _number(src, path, value, *, minimum=None, strict_min=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _err(src, path, f"expected a finite number, got {json.dumps(value)}")
    if minimum is not None and (value <= minimum if strict_min else value < minimum):
        raise _err(src, path, f"expected a number {'>' if strict_min else '>='} {minimum}, got {value}")
    return float(value)


def _vec3(src, path, value) -> np.ndarray:
    if (
        not isinstance(value, list)
        or len(value) != 3
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)
    ):
        raise _err(src, path, "expected 3 numbers")
    arr = np.array(value, float)
    if not np.all(np.isfinite(arr)):
        raise _err(src, path, "expected 3 finite numbers")
    return arr


def _box(src, path, value, kind="box") -> Box:
    if not isinstance(value, dict):
        raise _err(src, path, "expected an object with min and max")
    for key in ("min", "max"):
        if key not in value:
            raise _err(src, f"{path}.{key}", "missing")
    lo, hi = _vec3(src, f"{path}.min", value["min"]), _vec3(src, f"{path}.max", value["max"])
    bad = [a for a in range(3) if not lo[a] < hi[a]]
    if bad:
        axis = "xyz"[bad[0]]
        raise _err(src, path, f"min must be < max on every axis ({axis}: {lo[bad[0]]} >= {hi[bad[0]]})")
    return Box(lo, hi, str(value.get("id", "")))


def _check_keys(src, path, obj, allowed):
    # Unknown keys are allowed (later versions add fields), but a misspelt known
    # field is not detectable; we only insist on the type of the container.
    if not isinstance(obj, dict):
        raise _err(src, path, "expected an object")


def from_dict(doc, source: str = "<mission>") -> Mission:
    """Validate a parsed mission document; raise InputError naming source and field."""
    src = source
    if not isinstance(doc, dict):
        raise InputError(f"{src}: expected a JSON object at the top level")
    if "version" not in doc:
        raise _err(src, "version", "missing (expected 1)")
    if doc["version"] != VERSION or isinstance(doc["version"], bool):
        raise _err(src, "version", f"unsupported version {json.dumps(doc['version'])} (this reads version 1)")
    if "room" not in doc:
        raise _err(src, "room", "missing")
    room = _box(src, "room", doc["room"])
    if "start" not in doc:
        raise _err(src, "start", "missing")
    start = _vec3(src, "start", doc["start"])
    if not room.contains(start, strict=False):
        raise _err(src, "start", f"{start.tolist()} is outside the room")
    name = doc.get("name", "")
    if not isinstance(name, str):
        raise _err(src, "name", "expected a string")
    return_home = doc.get("return_home", False)
    if not isinstance(return_home, bool):
        raise _err(src, "return_home", "expected true or false")
    flight_height = _number(src, "flight_height", doc.get("flight_height", 1.0), minimum=0.0, strict_min=True)
    if start[2] + flight_height > room.max[2]:
        raise _err(src, "flight_height", f"start z + flight_height = {start[2] + flight_height} is above the room")

    vdoc = doc.get("vehicle", {})
    if not isinstance(vdoc, dict):
        raise _err(src, "vehicle", "expected an object")
    params = vdoc.get("params", "crazyflie2")
    if not isinstance(params, str) or not params:
        raise _err(src, "vehicle.params", "expected the name of a parameter set")
    vehicle = Vehicle(
        params=params,
        radius=_number(src, "vehicle.radius", vdoc.get("radius", DEFAULT_RADIUS), minimum=0.0),
        max_speed=_number(src, "vehicle.max_speed", vdoc.get("max_speed", DEFAULT_MAX_SPEED), minimum=0.0, strict_min=True),
        max_acceleration=_number(
            src, "vehicle.max_acceleration", vdoc.get("max_acceleration", DEFAULT_MAX_ACCELERATION), minimum=0.0, strict_min=True
        ),
    )

    obstacles = []
    odoc = doc.get("obstacles", [])
    if not isinstance(odoc, list):
        raise _err(src, "obstacles", "expected a list")
    oids = set()
    for i, o in enumerate(odoc):
        path = f"obstacles[{i}]"
        if not isinstance(o, dict):
            raise _err(src, path, "expected an object")
        if o.get("type", "box") != "box":
            raise _err(src, f"{path}.type", f"unsupported obstacle type {json.dumps(o.get('type'))} (version 1 has 'box')")
        box = _box(src, path, o)
        box.id = str(o.get("id", f"obstacle-{i + 1}"))
        if box.id in oids:
            raise _err(src, f"{path}.id", f"duplicate obstacle id {box.id!r}")
        oids.add(box.id)
        obstacles.append(box)

    if "jobs" not in doc:
        raise _err(src, "jobs", "missing")
    jdoc = doc["jobs"]
    if not isinstance(jdoc, list) or not jdoc:
        raise _err(src, "jobs", "expected a non-empty list")
    jobs, ids = [], {}
    for i, j in enumerate(jdoc):
        path = f"jobs[{i}]"
        if not isinstance(j, dict):
            raise _err(src, path, "expected an object")
        if "id" not in j:
            raise _err(src, f"{path}.id", "missing")
        jid = j["id"]
        if not isinstance(jid, str) or not jid:
            raise _err(src, f"{path}.id", "expected a non-empty string")
        if jid in ids:
            raise _err(src, f"{path}.id", f"duplicate job id {jid!r} (also jobs[{ids[jid]}])")
        ids[jid] = i
        if "position" not in j:
            raise _err(src, f"{path}.position", "missing")
        pos = _vec3(src, f"{path}.position", j["position"])
        if not room.contains(pos, strict=False):
            raise _err(src, f"{path}.position", f"job {jid}: {pos.tolist()} is outside the room")
        pr = j.get("priority", 1)
        if isinstance(pr, bool) or not isinstance(pr, int) or pr < 1:
            raise _err(src, f"{path}.priority", f"job {jid}: expected an integer >= 1, got {json.dumps(pr)}")
        dwell = _number(src, f"{path}.dwell", j.get("dwell", 0.0), minimum=0.0)
        for o in obstacles:
            if o.contains(pos, strict=False):
                raise _err(src, f"{path}.position", f"job {jid} is inside obstacle {o.id}")
        jobs.append(Job(jid, pos, pr, dwell))

    return Mission(room, start, jobs, obstacles, vehicle, name, return_home, flight_height, source=src)


def to_dict(m: Mission) -> dict:
    return {
        "version": VERSION,
        "name": m.name,
        "room": {"min": m.room.min.tolist(), "max": m.room.max.tolist()},
        "start": m.start.tolist(),
        "return_home": m.return_home,
        "flight_height": m.flight_height,
        "jobs": [
            {"id": j.id, "position": j.position.tolist(), "priority": j.priority, "dwell": j.dwell} for j in m.jobs
        ],
        "obstacles": [
            {"id": o.id, "type": "box", "min": o.min.tolist(), "max": o.max.tolist()} for o in m.obstacles
        ],
        "vehicle": {
            "params": m.vehicle.params,
            "radius": m.vehicle.radius,
            "max_speed": m.vehicle.max_speed,
            "max_acceleration": m.vehicle.max_acceleration,
        },
    }


def read_json(path):
    """A JSON file's document; errors name the file (and line and column)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: line {exc.lineno} column {exc.colno}: invalid JSON: {exc.msg}") from None


def load(path) -> Mission:
    """Read and validate a mission file. Errors name the file and the field path."""
    return from_dict(read_json(path), source=str(path))


def save(path, mission: Mission) -> None:
    """Write atomically (a reader sees the old file or the new one)."""
    write_text_atomic(path, json.dumps(to_dict(mission), indent=2) + "\n")
