"""Estimation in lock-step SITL flights (issue 12): latency compensation, the floor
target bounding flow drift, faults gated, counted and reported, the study's targets.
Deterministic (lock-step, fixed seeds)."""

import os

import pytest

from gcs.bench.estimation import TARGET_FLOW_Z_STD_M, TARGET_UWB_CIRCLE_RMSE_M, fly_row, hover_trajectory


def test_latency_compensation_beats_none_on_the_circle():
    on = fly_row("circle", "mocap")
    off = fly_row("circle", "mocap", {"est_delay_ms": 0})
    assert on["estimate_rmse_m"] < 0.5 * off["estimate_rmse_m"], (on, off)
    assert on["nees"] < off["nees"]


def test_targets_flow_laser_hover_z_and_uwb_circle():
    f = fly_row("hover", "flow-laser")
    assert f["z_std_m"] <= TARGET_FLOW_Z_STD_M, f
    u = fly_row("circle", "uwb-toa")
    assert u["estimate_rmse_m"] <= TARGET_UWB_CIRCLE_RMSE_M, u
    assert u["crlb_m"] > 0


def test_floor_target_bounds_flow_drift():
    free = fly_row("hover", "flow-laser")
    reset = fly_row("hover", "flow-laser", {"sensor": "floor-target=0,0"})
    xy = lambda r: (r["estimate_rmse_axis_m"]["x"] ** 2 + r["estimate_rmse_axis_m"]["y"] ** 2) ** 0.5
    assert xy(reset) < 0.08 and xy(reset) < 0.5 * xy(free), (free, reset)


def _fly_log(tmp_path, sensors, overrides, traj=None):
    from gcs.flight import fly
    from gcs.examples import circle_trajectory

    log = tmp_path / "f.tlog"
    r = fly(traj or circle_trajectory(), sensors=sensors, overrides=overrides, log=str(log))
    return r, log


def _status(log):
    from gcs.logs.tlog import decode

    flags, named = [], {}
    for _, m in decode(log):
        if m is None or m.get_srcSystem() != 1:
            continue
        if m.get_type() == "ESTIMATOR_STATUS":
            flags.append(m.flags)
        elif m.get_type() == "NAMED_VALUE_FLOAT":
            named[m.name] = m.value
    return flags, named


def test_dead_anchor_keeps_flying_and_nlos_outlier_is_gated_and_reported(tmp_path):
    r, log = _fly_log(tmp_path, "uwb-toa", {"sensor": "anchor-dead=4@4;anchor-nlos=2:2.0@6"})
    assert r["estimate_rmse_m"] < 0.1 and r["tracking_rmse_m"] < 0.15, r
    flags, named = _status(log)
    GLITCH, POS_ABS = 1024, 16
    assert named["est_gate"] > 0
    assert any(f & GLITCH for f in flags) and all(f & POS_ABS for f in flags[-20:])


def test_sensor_that_stops_is_reported_and_the_vehicle_lands(tmp_path):
    r, log = _fly_log(tmp_path, "uwb-toa", {"sensor": "sensor-stop=uwb@6"}, hover_trajectory(duration=12.0))
    flags, named = _status(log)
    CONST_POS = 128
    assert any(f & CONST_POS for f in flags)
    assert named["est_land"] >= 1
    assert r["vehicles"]["1"]["final_mode"] == "idle"
    assert r["vehicles"]["1"]["final_position"][2] < 0.3  # on (or near) the floor, not flown away
