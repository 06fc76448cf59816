"""Shared-vector cross-check of the SITL physics (firmware/sitl/sitl_physics.c) against
gcs.model.rigid_body.quaternion_dynamics (2.39) with body drag, for both parameter sets,
of one RK4 step against scipy's integrator, and of the DC rotor model (2.41)-(2.47)
with the Table A.1/A.2 correction against gcs.model.dc_motor."""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gcs.model import get_params
from gcs.model.rigid_body import quaternion_dynamics
from gcs.model import dc_motor
from gcs.model.rotors import wrench_from_rotor_speeds

CHECK = Path(__file__).resolve().parents[2] / "build" / "firmware" / "sitl" / "sitl_physics_check"
if os.environ.get("GCS_SITL_BINARY"):  # a helper's build: the checker beside its SITL
    CHECK = Path(os.environ["GCS_SITL_BINARY"]).with_name("sitl_physics_check")
pytestmark = pytest.mark.skipif(not CHECK.exists(), reason="firmware not built (make firmware)")


def random_states(rng, n):
    x = np.zeros((n, 13))
    x[:, 0:3] = rng.uniform(-2, 2, (n, 3))
    x[:, 3:6] = rng.uniform(-3, 3, (n, 3))
    q = rng.normal(size=(n, 4))
    x[:, 6:10] = q / np.linalg.norm(q, axis=1, keepdims=True)
    x[:, 10:13] = rng.uniform(-10, 10, (n, 3))
    return x


def run_check(lines):
    r = subprocess.run([str(CHECK)], input="\n".join(lines) + "\n", capture_output=True, text=True, check=True)
    return np.array([[float(v) for v in l.split()] for l in r.stdout.strip().splitlines()])


@pytest.mark.parametrize("name", ["crazyflie2", "thesis"])
def test_derivative_matches_gcs_model(name):
    rng = np.random.default_rng(11)
    x = random_states(rng, 200)
    u = np.c_[rng.uniform(0, 0.6, 200), rng.uniform(-1e-3, 1e-3, (200, 3))]
    lines = [f"{name} " + " ".join(f"{v:.17g}" for v in np.r_[xi, ui]) for xi, ui in zip(x, u)]
    got = run_check(lines)
    p = get_params(name)
    want = np.array([quaternion_dynamics(xi, ui, p, drag=True) for xi, ui in zip(x, u)])
    # the SITL takes its constants from the core's float32 parameter sets: agreement to
    # float32 rounding of mass, inertia, k, b (relative 6e-8; g = 9.81f differs by 4e-7 m/s^2), not double precision
    assert np.allclose(got, want, rtol=5e-6, atol=2e-6)
    assert not np.allclose(got, 0)


def test_rk4_step_matches_scipy_with_rotor_map():
    rng = np.random.default_rng(3)
    p = get_params("crazyflie2")
    for _ in range(20):
        x = random_states(rng, 1)[0]
        x[2] = 2.0  # well above the floor
        w = rng.uniform(1500, 2000, 4)
        dt = 1e-3
        got = run_check([f"step crazyflie2 " + " ".join(f"{v:.17g}" for v in np.r_[x, w, dt])])[0]
        # rotor speeds held at the command: the wrench is constant over the step
        u = wrench_from_rotor_speeds(w, p)
        sol = solve_ivp(lambda t, s: quaternion_dynamics(s, u, p, drag=True), (0, dt), x,
                        rtol=1e-12, atol=1e-12)
        ref = sol.y[:, -1]
        ref[6:10] /= np.linalg.norm(ref[6:10])
        assert np.allclose(got[:13], ref, rtol=1e-6, atol=1e-9)
        assert np.allclose(got[13:17], w)


def f32_motor(p):
    """The DC constants rounded to float32, as the C side takes them from fc_params."""
    from dataclasses import fields, replace

    m = p.motor
    return replace(m, **{f.name: float(np.float32(getattr(m, f.name))) for f in fields(m)})


def test_dc_rotor_derivative_and_voltage_match_gcs_model():
    """The same (Omega, i, U) and duty vectors through C and Python: J+/J- selection,
    the no-reverse clamp at Omega = 0, and the corrected voltage of the duty."""
    rng = np.random.default_rng(5)
    p = get_params("crazyflie2")
    w = np.r_[rng.uniform(0, 2600, 300), 0.0, 0.0, 1500.0]
    i = np.r_[rng.uniform(-1.0, 1.5, 300), -0.5, 0.2, 1500.0 * p.motor.b / p.motor.Kt]
    U = np.r_[rng.uniform(0, 4.0, 300), 0.0, 1.0, 2.0]
    got = run_check([f"dc crazyflie2 {a:.17g} {b:.17g} {c:.17g}" for a, b, c in zip(w, i, U)])
    m = f32_motor(p)
    want = np.array([dc_motor.rotor_derivative(a, b, c, m) for a, b, c in zip(w, i, U)])
    assert np.allclose(got, want, rtol=1e-9, atol=1e-6)
    assert got[300, 0] == 0.0  # at rest with a braking current: no reverse spin
    # both inertias occur in the vectors
    torque = p.motor.Kt * i - p.motor.b * w
    assert (w * torque > 0).any() and (w * torque < 0).any()
    d = np.linspace(0.0, 1.0, 41)
    got = run_check([f"volt crazyflie2 {v:.17g}" for v in d])
    assert np.allclose(got[:, 0], dc_motor.voltage_of_duty(d, p), rtol=1e-6, atol=1e-9)
    assert np.allclose(got[:, 1], dc_motor.table_a1_speed(d, p), rtol=1e-6)


def test_dc_step_matches_python_rk4_and_scipy():
    """One 1 ms SITL step with DC rotors at float32 duties: rotor states as the Python
    twin's RK4, the whole 21-state as scipy's integrator of the coupled system."""
    rng = np.random.default_rng(8)
    p = get_params("crazyflie2")
    m = p.motor
    for _ in range(10):
        x = np.zeros(21)
        x[:13] = random_states(rng, 1)[0]
        x[2] = 2.0
        x[13:17] = rng.uniform(800, 2200, 4)
        x[17:21] = x[13:17] * m.b / m.Kt + rng.normal(0, 0.05, 4)
        duty = np.asarray(rng.uniform(0.1, 0.95, 4), dtype=np.float32).astype(float)
        got = run_check(["dcstep crazyflie2 " + " ".join(f"{v:.17g}" for v in np.r_[x, duty, 1e-3])])[0]
        for r in range(4):
            twin = dc_motor.simulate([duty[r]], 1e-3, p, x0=(x[13 + r], x[17 + r]))[-1]
            assert np.allclose([got[13 + r], got[17 + r]], twin, rtol=1e-6, atol=1e-7)
        U = dc_motor.voltage_of_duty(duty, p)

        def f(t, s):
            ds = np.zeros(21)
            ds[:13] = quaternion_dynamics(s[:13], wrench_from_rotor_speeds(s[13:17], p), p, drag=True)
            for r in range(4):
                ds[13 + r], ds[17 + r] = dc_motor.rotor_derivative(s[13 + r], s[17 + r], U[r], m)
            return ds

        ref = solve_ivp(f, (0, 1e-3), x, rtol=1e-11, atol=1e-11).y[:, -1]
        ref[6:10] /= np.linalg.norm(ref[6:10])
        assert np.allclose(got, ref, rtol=1e-5, atol=1e-6)


def test_dc_rotor_settles_on_table_a1():
    """Thesis erratum check: with the correction, the DC rotor at duty d settles on
    Table A.1's speed (the printed Table A.2 would be 23 % low at hover), in C and in
    Python; spin-down is slower than spin-up (J- > J+, Figure 2.3)."""
    p = get_params("crazyflie2")
    fits = dc_motor.static_map_fits(p)
    assert fits["hover_speed_table_A2"] / fits["hover_speed_table_A1"] == pytest.approx(0.77, abs=0.01)
    lo, hi = fits["best_linear_rel_error_range"]
    assert lo < -0.3 and hi > 0.1  # no single gain reconciles the tables
    for d in (0.3, 0.54, 0.9):
        want = float(dc_motor.table_a1_speed(d, p))
        c_speed = run_check([f"dcrun crazyflie2 {d} 4.0"])[0, 0]
        twin = dc_motor.simulate(np.full(4000, d), 1e-3, p)[-1, 0]
        assert c_speed == pytest.approx(want, rel=1e-3)
        assert twin == pytest.approx(c_speed, rel=1e-5)
    up = dc_motor.simulate(np.full(3000, 1.0), 1e-3, p)
    down = dc_motor.simulate(np.zeros(3000), 1e-3, p, x0=tuple(up[-1]))
    w_end = up[-1, 0]
    t_up = np.argmax(up[:, 0] > 0.63 * w_end)
    t_down = np.argmax(down[:, 0] < 0.37 * w_end)
    assert t_down > 1.5 * t_up
