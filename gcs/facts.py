"""The facts the ground shares with the flight core, read from their one source,
firmware/shared/facts.toml (the C side gets them as the generated fc_shared.h, see
firmware/shared/generate.py). Import the names here; never type the values again."""

from __future__ import annotations

import importlib.util
import tomllib
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[1] / "firmware" / "shared" / "facts.toml"

with open(SOURCE, "rb") as _f:
    FACTS: dict = tomllib.load(_f)

# The generator's own reading of the vehicle tables (a set's `base`, the checks), so
# both sides resolve them by one rule.
_spec = importlib.util.spec_from_file_location("fc_shared_generate", SOURCE.with_name("generate.py"))
_generate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_generate)

_mav, _traj, _acc = FACTS["mavlink"], FACTS["trajectory"], FACTS["acceptance"]
_par, _uwb = FACTS["params"], FACTS["uwb"]

# MAVLink: component ids, the forced-disarm magic, HEARTBEAT.custom_mode layout
AUTOPILOT_COMPID: int = _mav["autopilot_compid"]
TRUTH_COMPID: int = _mav["truth_compid"]
EMERGENCY_MAGIC = float(_mav["emergency_magic"])
CUSTOM_MODE_MODE_BITS: int = _mav["custom_mode_mode_bits"]
CUSTOM_MODE_LINK_LOST_SHIFT: int = _mav["custom_mode_link_lost_shift"]
CUSTOM_MODE_LINK_LOST_BITS: int = _mav["custom_mode_link_lost_bits"]
CUSTOM_MODE_LANDED_SHIFT: int = _mav["custom_mode_landed_shift"]
MODES: tuple[str, ...] = tuple(_mav["modes"])
CAPACITY_PARAM: str = _mav["capacity_param"]

# Trajectory memory and pieces: POLY7, BEZIER3, SINUSOID, HOLD are the type values
TRAJ_CAPACITY: int = _traj["capacity"]
PIECE_COEFFS: int = _traj["piece_coeffs"]
PIECE_TYPES: tuple[str, ...] = tuple(_traj["piece_types"])
POLY7, BEZIER3, SINUSOID, HOLD = (PIECE_TYPES.index(n) for n in ("POLY7", "BEZIER3", "SINUSOID", "HOLD"))
PIECE_MAX_DURATION = float(_traj["piece_max_duration_s"])
TRAJ_MAX_TOTAL_US: int = _traj["max_total_us"]

# Acceptance: limits (SI) and the bounds of the check's own work
ACCEPTANCE: dict = dict(_acc)

# Parameter sets, controllers, named SE(3) gain sets {name: (kp, kv, kr, kw)}
PARAM_SETS: tuple[str, ...] = tuple(_par["sets"])
CONTROLLERS: tuple[str, ...] = tuple(_par["controllers"])
ROTOR_CONTROLS: tuple[str, ...] = tuple(_par["rotor_controls"])
GAIN_SETS: dict[str, tuple[float, float, float, float]] = {
    g["name"]: (float(g["kp"]), float(g["kv"]), float(g["kr"]), float(g["kw"])) for g in _par["gain_sets"]}
DEFAULT_GAIN_SET: str = _par["default_gain_set"]
# {set: its vehicle table}: mass, inertia, rotors, motor, rotor control, LQR (facts.toml
# [params.vehicles.*], `base` resolved); gcs.model.params builds VehicleParams of these.
VEHICLES: dict[str, dict] = _generate.vehicles(_par)
# g of the acceptance's thrust rule |a + g e_z|: the sets' gravity, which they share
# (FC_SHARED_ACCEPT_GRAVITY by the same rule).
ACCEPTANCE_GRAVITY: float = float(_generate.thrust_rule_gravity(VEHICLES))

# Table 4.4, {name: {delta, lambda[, c1, c2]}}: RLS (4.12) and constant-trace RLS (4.13)
# of the rotor's current model (gcs.model.rls; FC_SHARED_RLS_<NAME>).
RLS_TABLE_4_4: dict[str, dict[str, float]] = {
    name: {k: float(x) for k, x in v.items()} for name, v in _generate.rls_tables(FACTS["rls"]).items()}

UWB_RANGE_SIGMA_M: float = float(_uwb["range_sigma_m"])  # c sigma of thesis 6.4
# Table 6.1 (m): the UWB anchors the SITL ranges to when a mission names none
UWB_ANCHORS_TABLE_6_1: tuple[tuple[float, float, float], ...] = tuple(
    tuple(float(v) for v in row) for row in _uwb["anchors_table_6_1"])

# The battery: the SITL's model and the core's low-battery landing
_bat = FACTS["battery"]
BATTERY_FULL_V: float = float(_bat["full_v"])
BATTERY_EMPTY_V: float = float(_bat["empty_v"])
BATTERY_LOW_V: float = float(_bat["low_v"])
BATTERY_HOVER_ENDURANCE_S: float = float(_bat["hover_endurance_s"])
BATTERY_LOW_FRACTION: float = (BATTERY_LOW_V - BATTERY_EMPTY_V) / (BATTERY_FULL_V - BATTERY_EMPTY_V)
