"""Differential flatness (3.7)-(3.30). Parameter set: crazyflie2, drag off where the
flat model is compared with simulation (the flat model has no drag, (3.11))."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gcs.examples import figure_eight
from gcs.flatness import flat_states, preview
from gcs.model import get_params
from gcs.model.rigid_body import quaternion_dynamics
from gcs.model.rotation import quat_multiply, quat_conjugate, quat_to_matrix, vee

P = get_params("crazyflie2")


def _flat_at(traj, t):
    d = traj.evaluate(np.atleast_1d(t))
    return flat_states(d[:, :, :3], d[:3, :, 3], P)


def _attitude_error(qa, qb):
    """Rotation angle between two unit quaternions [rad]."""
    dq = quat_multiply(quat_conjugate(qa), qb)
    return 2 * np.arctan2(np.linalg.norm(dq[..., 1:], axis=-1), np.abs(dq[..., 0]))


def test_hover_is_trivial():
    pos = np.zeros((5, 3, 3))
    s = flat_states(pos, np.zeros((3, 3)), P)
    np.testing.assert_allclose(s.thrust, P.weight)
    np.testing.assert_allclose(s.torque, 0, atol=1e-20)
    np.testing.assert_allclose(s.quaternion, [[1, 0, 0, 0]] * 3)
    np.testing.assert_allclose(s.rotor_speed, np.sqrt(P.weight / (4 * P.k)))
    assert s.feasible.all() and not s.singular.any()


def test_yaw_is_zyx_yaw():
    from gcs.model.rotation import quat_to_euler

    pos = np.zeros((5, 1, 3))
    pos[2, 0] = [1.0, -0.5, 0.3]  # tilted
    for psi in (-2.5, 0.4, 3.0):
        s = flat_states(pos, np.array([[psi], [0.0], [0.0]]), P)
        assert quat_to_euler(s.quaternion)[0, 2] == pytest.approx(psi)


def test_open_loop_feed_forward_tracks_trajectory(yaw_trajectory):
    """(a): the flatness thrust and torques fed open loop into the quaternion model
    (drag off) reproduce the trajectory: position within 1 mm, attitude within 1e-3
    rad over 3 s."""
    traj = yaw_trajectory
    no_drag = P.with_(drag_diag=(0.0, 0.0, 0.0))
    s0 = _flat_at(traj, 0.0)
    d0 = traj.evaluate(np.array([0.0]))
    x0 = np.concatenate([d0[0, 0, :3], d0[1, 0, :3], s0.quaternion[0], s0.omega[0]])

    def u(t):
        s = _flat_at(traj, t)
        return np.concatenate([s.thrust, s.torque[0]])

    t_eval = np.linspace(0, 3.0, 301)
    sol = solve_ivp(lambda t, x: quaternion_dynamics(x, u(t), no_drag, drag=False), (0, 3.0), x0,
                    method="DOP853", rtol=1e-11, atol=1e-12, t_eval=t_eval)
    assert sol.success
    ref = traj.evaluate(t_eval)
    pos_err = np.linalg.norm(sol.y[:3].T - ref[0, :, :3], axis=1).max()
    q_sim = sol.y[6:10].T / np.linalg.norm(sol.y[6:10], axis=0)[:, None]
    att_err = _attitude_error(q_sim, _flat_at(traj, t_eval).quaternion).max()
    print(f"open-loop feed-forward over 3 s: max position error {pos_err:.2e} m, max attitude error {att_err:.2e} rad")
    assert pos_err < 1e-3
    assert att_err < 1e-3


def test_body_rates_and_accelerations_match_finite_differences(yaw_trajectory):
    """(c): omega = vee(R^T dR/dt) and alpha = d omega/dt by finite differences."""
    t = np.linspace(0.1, 2.9, 57) + 0.013  # away from the knots, where snap jumps
    h = 1e-5
    s, sp, sm = (_flat_at(yaw_trajectory, t + dt) for dt in (0.0, h, -h))
    R_dot = (sp.rotation - sm.rotation) / (2 * h)
    omega_fd = vee(np.swapaxes(s.rotation, 1, 2) @ R_dot)
    np.testing.assert_allclose(s.omega, omega_fd, atol=1e-6)
    alpha_fd = (sp.omega - sm.omega) / (2 * h)
    np.testing.assert_allclose(s.alpha, alpha_fd, atol=1e-4 * max(1.0, np.abs(s.alpha).max()))
    # ZYX angle rates (3.19)-(3.20) by finite differences of the angles
    from gcs.model.rotation import quat_to_euler

    eta_fd = (quat_to_euler(sp.quaternion) - quat_to_euler(sm.quaternion)) / (2 * h)
    np.testing.assert_allclose(s.euler_rates, eta_fd, atol=1e-5)
    # thrust rate, and the quaternion is the one of the rotation
    np.testing.assert_allclose(s.thrust_rate, (sp.thrust - sm.thrust) / (2 * h), rtol=1e-5, atol=1e-8)
    np.testing.assert_allclose(quat_to_matrix(s.quaternion), s.rotation, atol=1e-12)


def _geometric_controller(x, ref, params):
    """A continuous SE(3)-type controller for the reconstruction test (any stabilising
    controller will do)."""
    p, v, q, w = x[:3], x[3:6], x[6:10] / np.linalg.norm(x[6:10]), x[10:13]
    R = quat_to_matrix(q)
    pr, vr, ar, yaw = ref
    f = params.mass * (6.0 * (pr - p) + 4.0 * (vr - v) + ar + [0, 0, params.gravity])
    z = f / np.linalg.norm(f)
    x_c = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    y = np.cross(z, x_c)
    y /= np.linalg.norm(y)
    Rd = np.column_stack([np.cross(y, z), y, z])
    e_R = 0.5 * vee(Rd.T @ R - R.T @ Rd)
    I = params.inertia
    tau = I @ (-120.0 * e_R - 20.0 * w) + np.cross(w, I @ w)
    return np.concatenate([[f @ R[:, 2]], tau])


def test_reconstruction_from_numerically_differentiated_flight():
    """(b), section 3.1, figures 3.3-3.5: simulate a closed-loop flight, differentiate
    the position numerically to 4th order, and recover attitude, rates and torques."""
    params = P.with_(drag_diag=(0.0, 0.0, 0.0))

    def ref(t):
        return (np.array([0.5 * np.sin(0.75 * t), 0.3 * np.cos(0.5 * t), 1 + 0.5 * np.sin(0.75 * t)]),
                np.array([0.375 * np.cos(0.75 * t), -0.15 * np.sin(0.5 * t), 0.375 * np.cos(0.75 * t)]),
                np.array([-0.28125 * np.sin(0.75 * t), -0.075 * np.cos(0.5 * t), -0.28125 * np.sin(0.75 * t)]),
                0.6 * np.sin(0.4 * t))

    def rhs(t, x):
        return quaternion_dynamics(x, _geometric_controller(x, ref(t), params), params, drag=False)

    x0 = np.concatenate([[0.0, 0.3, 1.0], [0.375, 0, 0.375], [1, 0, 0, 0], [0, 0, 0]])
    sol = solve_ivp(rhs, (0, 6.0), x0, method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
    h = 5e-3
    t = np.linspace(1.0, 5.0, 81)
    # 7-point central stencils of the position (the thesis differentiates numerically)
    offsets = np.arange(-3, 4)
    samples = np.stack([sol.sol(t + k * h) for k in offsets])  # (7, 13, N)
    stencils = {
        1: np.array([-1, 9, -45, 0, 45, -9, 1]) / (60 * h),
        2: np.array([2, -27, 270, -490, 270, -27, 2]) / (180 * h**2),
        3: np.array([1, -8, 13, 0, -13, 8, -1]) / (8 * h**3),
        4: np.array([-1, 12, -39, 56, -39, 12, -1]) / (6 * h**4),
    }
    pos = np.zeros((5, t.size, 3))
    pos[0] = samples[3, :3].T
    for k, c in stencils.items():
        pos[k] = np.einsum("k,kin->ni", c, samples[:, :3])
    yaw_ref = np.stack([0.6 * np.sin(0.4 * t), 0.24 * np.cos(0.4 * t), -0.096 * np.sin(0.4 * t)])
    # the yaw flat output is the simulated ZYX yaw (the controller tracks it closely but
    # not exactly): take it from the simulation and differentiate it the same way
    from gcs.model.rotation import quat_to_euler

    yaw_s = np.stack([quat_to_euler((samples[k, 6:10] / np.linalg.norm(samples[k, 6:10], axis=0)).T)[:, 2] for k in range(7)])
    yaw = np.stack([yaw_s[3], stencils[1] @ yaw_s, stencils[2] @ yaw_s])
    assert np.abs(yaw[0] - yaw_ref[0]).max() < 0.2
    s = flat_states(pos, yaw, params)
    truth = sol.sol(t)
    q_true = truth[6:10].T / np.linalg.norm(truth[6:10], axis=0)[:, None]
    w_true = truth[10:13].T
    tau_true = np.array([_geometric_controller(truth[:, i], ref(ti), params)[1:] for i, ti in enumerate(t)])
    att_err = _attitude_error(q_true, s.quaternion).max()
    rate_err = np.abs(s.omega - w_true).max()
    tau_err = np.abs(s.torque - tau_true).max() / np.abs(tau_true).max()
    print(f"reconstruction: attitude {att_err:.1e} rad, rates {rate_err:.1e} rad/s, torque {tau_err:.1e} of max")
    assert att_err < 1e-4
    assert rate_err < 1e-3
    assert tau_err < 1e-2


def test_singular_samples_are_flagged_and_finite():
    pos = np.zeros((5, 3, 3))
    pos[2, 0] = [0, 0, -P.gravity]  # free fall
    pos[3, 0] = [1.0, 0.0, 0.0]
    pos[2, 1] = [0.0, 50.0, -P.gravity]  # z_B along y_G = y_C at yaw 0
    pos[4, 1] = [0.0, 1.0, 0.0]
    yaw = np.zeros((3, 3))
    yaw[1] = 0.5
    s = flat_states(pos, yaw, P)
    assert s.singular[0] and s.singular[1] and not s.singular[2]
    assert not s.feasible[0] and not s.feasible[1] and s.feasible[2]
    for a in (s.quaternion, s.omega, s.alpha, s.torque, s.thrust, s.rotor_speed, s.pwm):
        assert np.all(np.isfinite(a))


def test_non_finite_flat_outputs_are_refused():
    pos = np.zeros((5, 2, 3))
    pos[2, 1, 0] = np.nan
    with pytest.raises(ValueError, match="must be finite"):
        flat_states(pos, np.zeros((3, 2)), P)


def test_feasibility_flags_aggressive_motion(yaw_trajectory):
    t, s = preview(yaw_trajectory, 200, P)
    assert s.feasible.all()
    # the same path flown 3x faster needs more than the rotors can give
    from gcs.trajectory import Trajectory

    fast = yaw_trajectory.coeffs * (3.0 ** np.arange(8))[None, None, :]
    t2, s2 = preview(Trajectory(yaw_trajectory.durations / 3.0, fast), 200, P)
    assert not s2.feasible.all()
    assert s2.reasons["rotor_speed"].any()
    _, s3 = preview(yaw_trajectory, 200, P, max_body_rate=0.1)
    assert s3.reasons["body_rate"].any() and not s3.feasible.all()


def test_pwm_follows_rotor_speeds(yaw_trajectory):
    from gcs.model.rotors import duty_to_rotor_thrust

    _, s = preview(yaw_trajectory, 50, P)
    np.testing.assert_allclose(duty_to_rotor_thrust(s.pwm, P), P.k * s.rotor_speed**2, rtol=1e-9)


def test_strided_input_gives_the_same_states_and_bad_shapes_are_refused():
    traj = figure_eight()
    d = traj.evaluate(np.linspace(0.0, traj.duration, 257), 4)
    strided = flat_states(d[:, :, :3], d[:3, :, 3])  # views with strides, read in place
    packed = flat_states(np.ascontiguousarray(d[:, :, :3]), np.ascontiguousarray(d[:3, :, 3]))
    for name in ("rotation", "quaternion", "omega", "alpha", "thrust", "rotor_speed", "pwm"):
        assert np.array_equal(getattr(strided, name), getattr(packed, name)), name
    with pytest.raises(ValueError, match="must be"):
        flat_states(d[:, :, :2], d[:3, :, 3])
    with pytest.raises(ValueError, match="finite"):
        bad = np.ascontiguousarray(d[:, :, :3])
        bad[4, 100, 2] = np.inf
        flat_states(bad, d[:3, :, 3])


def _unfused_rotor_stage(s, p, configuration=None, max_body_rate=None):
    """The rotor maps and limit checks of `s` recomputed the unfused way, as
    flat_states ran them after its kernel before issue 15 fused them in:
    `gcs.model.rotors` on whole arrays. (speed, pwm, rotor, thrust, body-rate flags)."""
    from gcs.model.rotors import rotor_speeds_squared, rotor_thrust_to_duty, saturate_squares, thrust_limits, thrust_upper_bound

    wrench = np.column_stack([s.thrust, s.torque])
    sq, reachable = saturate_squares(rotor_speeds_squared(wrench, p, configuration), p)
    t_min, _ = thrust_limits(p)
    thrust_ok = (s.thrust >= t_min) & (s.thrust <= thrust_upper_bound(s.rotation[:, 2, 2], p))
    rate = np.zeros(s.thrust.size, bool) if max_body_rate is None else (s.omega**2).sum(axis=1) > max_body_rate**2
    return np.sqrt(sq), rotor_thrust_to_duty(p.k * sq, p), ~reachable, ~thrust_ok, rate


def _case(name):
    """(trajectory, samples per second, configuration, max body rate) of a real trajectory."""
    from pathlib import Path

    from gcs.trajectory import Trajectory, read_csv

    missions = Path(__file__).resolve().parent.parent / "missions"
    if name == "looping":  # a flip: upside-down samples, where (5.3) bounds the thrust
        return read_csv(missions / "looping.csv"), 1200.0, None, None
    fig8 = read_csv(missions / "figure8.csv")
    if name == "figure8_3x":  # three times faster: beyond the rotors and the thrust range
        return Trajectory(fig8.durations / 3.0, fig8.coeffs * (3.0 ** np.arange(8))[None, None, :]), 3000.0, None, None
    return fig8, 1000.0, ("+" if name == "plus" else None), (2.0 if name == "rate" else None)


@pytest.mark.parametrize("name", ["figure8", "looping", "figure8_3x", "plus", "rate"])
def test_fused_rotor_stage_matches_the_unfused_numpy_path(name):
    """The rotor speeds, PWM and limit flags the kernel computes in its loop are the
    whole-array `gcs.model.rotors` path's on real trajectories (missions/*.csv)."""
    traj, rate_hz, cfg, max_rate = _case(name)
    _, s = preview(traj, rate_hz, P, cfg, max_rate)
    speed, pwm, rotor_bad, thrust_bad, rate_bad = _unfused_rotor_stage(s, P, cfg, max_rate)
    assert s.thrust.size > 5000
    np.testing.assert_allclose(s.rotor_speed, speed, rtol=1e-12, atol=1e-9 * P.omega_max)
    np.testing.assert_allclose(s.pwm, pwm, rtol=0, atol=1e-12)
    assert np.array_equal(s.reasons["rotor_speed"], rotor_bad)
    assert np.array_equal(s.reasons["thrust"], thrust_bad)
    assert np.array_equal(s.reasons.get("body_rate", np.zeros_like(rate_bad)), rate_bad)
    assert np.array_equal(s.feasible, ~(s.singular | rotor_bad | thrust_bad | rate_bad))
    assert s.rotor_speed.flags.c_contiguous and s.pwm.flags.c_contiguous
    if name == "looping":
        assert (s.rotation[:, 2, 2] < -0.5).any()
    if name == "figure8_3x":  # the checks and S_Omega did something
        assert rotor_bad.any() and thrust_bad.any() and not rotor_bad.all()
        assert (s.rotor_speed == P.omega_max).any() and (s.rotor_speed == P.omega_min).any() and (s.pwm == 0.0).any()
    if name == "rate":
        assert rate_bad.any() and not rate_bad.all()
