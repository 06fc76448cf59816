"""The flight core's rotor MRAC and RLS (firmware/src/fc_mrac.c, fc_rls.c) against their
Python twins (gcs.model.rotor_control, gcs.model.rls) on the same inputs: the Python
side writes inputs and its outputs, the C test test_rotor_closed replays them
(FC_ROTOR_TWIN). Also the Python twins' own behaviour (4.12)-(4.13), (B.11)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gcs.model.rls import TABLE_4_4, Rls, current_model, nominal_theta, regressor
from gcs.model.rotor_control import MracParams, RotorMrac, RotorPid, RotorPidGains, simulate, voltage_max

REPO = Path(__file__).resolve().parents[2]


def _build_dir() -> Path:
    sitl = os.environ.get("GCS_SITL_BINARY")
    return Path(sitl).resolve().parents[1] if sitl else REPO / "build" / "firmware"


def _f32(x):
    return float(np.float32(x))


def test_c_and_python_twins_agree(tmp_path):
    exe = _build_dir() / "test_rotor_closed"
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    rng = np.random.default_rng(3)
    lines = []
    m = RotorMrac(MracParams(u_max=1e9))
    n = 1500
    lines.append(f"mrac {n}")
    for k in range(n):
        uc = _f32(1750.0 + 500.0 * np.sign(np.sin(0.004 * k)))
        y = _f32(1500.0 + 300.0 * np.sin(0.01 * k) + rng.normal(0, 15))
        u = m.update(uc, y)
        lines.append(f"{uc:.9g} {y:.9g} {u:.9g} {m.theta_u:.9g} {m.theta_y:.9g}")
    est = Rls(TABLE_4_4["ct-rls"])
    th = nominal_theta()
    I, U = [0.0, 0.0], [0.0, 0.0]
    lines.append(f"rls {n}")
    for k in range(n):
        phi = np.array([_f32(v) for v in regressor(I, U)])
        y = _f32(phi @ th)  # noise-free: float32 vs float64 stay close
        est.update(phi, y)
        lines.append(" ".join(f"{v:.9g}" for v in (*phi, y, *est.theta)))
        I = [y, I[0]]
        U = [_f32(2.6 + 0.5 * np.sin(2 * np.pi * k * 0.002) + 0.3 * np.sin(14 * np.pi * k * 0.002)), U[0]]
    f = tmp_path / "twin.txt"
    f.write_text("\n".join(lines) + "\n")
    r = subprocess.run([str(exe)], env={**os.environ, "FC_ROTOR_TWIN": str(f)},
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout[-3000:]
    assert "twin comparison skipped" not in r.stdout


def test_nominal_current_model_matches_the_thesis_text():
    # 4.3: a1 ~ -1.95, a0 ~ 0.97, b1 ~ 0.02, b0 ~ -0.02, poles |z| ~ 0.98 at h = 0.002
    a1, a0, b1, b0 = nominal_theta()
    assert a1 == pytest.approx(-1.95, abs=0.01)
    assert a0 == pytest.approx(0.97, abs=0.015)
    assert b1 == pytest.approx(0.02, abs=0.005) and b0 == pytest.approx(-0.02, abs=0.005)
    assert np.abs(np.roots([1, a1, a0])) == pytest.approx(0.98, abs=0.005)


def test_rls_tracks_and_constant_trace_holds_its_trace():
    th = np.array([-1.6, 0.64, 0.5, 0.3])
    for name, p in TABLE_4_4.items():
        est = Rls(p if name == "ct-rls" else p.__class__(delta=100.0, lam=p.lam))
        I, U = [0.0, 0.0], [0.0, 0.0]
        for k in range(2000):
            phi = regressor(I, U)
            y = phi @ th
            est.update(phi, y)
            I, U = [y, I[0]], [np.sin(0.05 * k) + 0.5 * np.sin(0.31 * k), U[0]]
        assert np.linalg.norm(est.theta - th) < 1e-2, name
        if name == "ct-rls":
            assert np.trace(est.P) == pytest.approx(p.c1 + 4 * p.c2, rel=1e-9)


def test_rotor_pid_and_mrac_follow_a_step_on_the_dc_rotor():
    h = 0.002
    ref = np.full(int(8.0 / h), 2000.0)
    pid = simulate(RotorPid(RotorPidGains(u_max=voltage_max())), ref, h, noise_std=0.0)
    mrac = simulate(RotorMrac(MracParams(u_max=voltage_max())), ref, h, noise_std=0.0)
    assert pid["speed"][-1] == pytest.approx(2000.0, abs=10.0)
    assert mrac["speed"][-1] == pytest.approx(2000.0, abs=100.0)
    assert np.all(pid["voltage"] <= voltage_max() + 1e-12)
    # the PID rises faster than the MRAC whose gains start at 0 (Table 4.3, test 1)
    k = int(1.0 / h)
    assert abs(2000 - pid["speed"][k]) < abs(2000 - mrac["speed"][k])
