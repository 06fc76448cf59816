"""Shared-vector cross-check of the SITL physics (firmware/sitl/sitl_physics.c) against
gcs.model.rigid_body.quaternion_dynamics (2.39) with body drag, for both parameter sets,
and of one RK4 step against scipy's integrator."""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gcs.model import get_params
from gcs.model.rigid_body import quaternion_dynamics
from gcs.model.rotors import wrench_from_rotor_speeds

CHECK = Path(__file__).resolve().parents[1] / "build" / "firmware" / "sitl" / "sitl_physics_check"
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
        assert np.allclose(got[13:], w)
