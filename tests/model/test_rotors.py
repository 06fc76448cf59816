import numpy as np
import pytest

from gcs.errors import InputError
from gcs.model import get_params
from gcs.model.rotors import (
    duty_to_rotor_thrust,
    mixer,
    rotor_speeds,
    rotor_thrust_to_duty,
    saturate_thrust,
    saturate_torque,
    thrust_limits,
    thrust_upper_bound,
    torque_limits,
    wrench_from_rotor_speeds,
    wrench_to_duty,
)

P = get_params("crazyflie2")


def test_named_sets_differ_only_in_yaw_coefficient():
    cf, th = get_params("crazyflie2"), get_params("thesis")
    assert cf.mass == th.mass == 0.027
    assert cf.b == pytest.approx(0.006 * 2.2e-8)
    assert th.b == 1e-9
    with pytest.raises(InputError, match="unknown vehicle parameter set 'nope'"):
        get_params("nope")


@pytest.mark.parametrize("cfg", ["x", "+"])
@pytest.mark.parametrize("name", ["crazyflie2", "thesis"])
def test_mixer_round_trip(cfg, name):
    omega = np.random.default_rng(1).uniform(1000, 2400, (50, 4))
    wrench = wrench_from_rotor_speeds(omega, name, cfg)
    back, ok = rotor_speeds(wrench, name, cfg)
    assert ok.all()
    np.testing.assert_allclose(back, omega, rtol=1e-10)


def test_x_configuration_signs_follow_2_9():
    hover = np.full(4, 1700.0)
    base = wrench_from_rotor_speeds(hover, P)
    # rotors 3 and 4 (left side) faster: positive roll torque
    assert wrench_from_rotor_speeds(hover + [0, 0, 50, 50], P)[1] > base[1]
    # rotors 2 and 3 (back) faster: positive pitch torque (nose down)
    assert wrench_from_rotor_speeds(hover + [0, 50, 50, 0], P)[2] > base[2]
    # rotors 2 and 4 faster: positive yaw torque, (A.4)
    assert wrench_from_rotor_speeds(hover + [0, 50, 0, 50], P)[3] > 0
    np.testing.assert_allclose(mixer(P)[0], P.k)


def test_hover_rotor_speed_matches_thesis():
    omega, ok = rotor_speeds(np.array([P.weight, 0, 0, 0]), P)
    assert ok
    assert 1700 < omega[0] < 1900  # "hover about 1750-1880 rad/s"


def test_unreachable_wrench_is_flagged_and_saturated():
    omega, ok = rotor_speeds(np.array([2.0, 0, 0, 0]), P)  # far above 4 k Omega_max^2
    assert not ok
    np.testing.assert_allclose(omega, P.omega_max)
    omega, ok = rotor_speeds(np.array([P.weight, 1e-2, 0, 0]), P)  # roll torque too large
    assert not ok and omega.min() == 0.0


def test_duty_map_inverts_table_a1():
    d = np.linspace(0, 1, 11)
    np.testing.assert_allclose(rotor_thrust_to_duty(duty_to_rotor_thrust(d, P), P), d, atol=1e-12)
    # all four at full duty give 0.35 + 0.26 N
    assert 4 * duty_to_rotor_thrust(1.0, P) == pytest.approx(0.61)


def test_open_loop_chain_4_1():
    wrench = np.array([P.weight, 2e-5, -1e-5, 1e-7])
    d = wrench_to_duty(wrench, P)
    f = duty_to_rotor_thrust(d, P)
    omega = np.sqrt(f / P.k)
    np.testing.assert_allclose(wrench_from_rotor_speeds(omega, P), wrench, rtol=1e-9, atol=1e-15)


def test_thrust_saturation_5_2_5_3():
    t_min, t_max = thrust_limits(P)
    assert 0 < t_min < P.weight < t_max < 4 * P.k * P.omega_max**2
    assert thrust_upper_bound(1.0, P) == pytest.approx(t_max)  # upright
    assert thrust_upper_bound(-1.0, P) == pytest.approx(t_min)  # inverted: T- = T_min
    # continuous through the horizontal and monotone on the inverted side
    assert thrust_upper_bound(-1e-9, P) == pytest.approx(t_max)
    c = np.linspace(-1, 0, 50)
    assert np.all(np.diff(thrust_upper_bound(c, P)) >= 0)
    assert saturate_thrust(10.0, 1.0, P) == pytest.approx(t_max)
    assert saturate_thrust(0.0, 1.0, P) == pytest.approx(t_min)


def test_torque_saturation_keeps_rotors_in_range_at_hover():
    lim = torque_limits(P)
    tau = saturate_torque(np.array([1.0, -1.0, 1.0]), P)
    np.testing.assert_allclose(np.abs(tau), lim)
    for axis in range(3):
        w = np.array([P.weight, 0.0, 0.0, 0.0])
        w[1 + axis] = lim[axis]
        assert rotor_speeds(w, P)[1]


def test_rotor_map_formulas_compile_to_the_numpy_values():
    """gcs.model.rotor_maps is the one source of the rotor maps: `gcs.model.rotors`
    applies its functions to arrays, the flatness kernel compiles them with numba and
    applies them per sample. Both give the same numbers, NaN included."""
    from gcs import flatness_kernel as fk
    from gcs.model import rotor_maps as rm

    lo, hi = P.omega_min**2, P.omega_max**2
    t_min, t_max = thrust_limits(P)
    c1, c2 = P.duty_to_thrust
    x = np.r_[np.linspace(-0.5 * hi, 1.5 * hi, 41), lo, hi, hi * (1 + 1e-13), lo - 1e-10, np.nan]
    f = np.r_[np.linspace(-0.05, 0.3, 37), 0.0, np.nan]
    c = np.r_[np.linspace(-1.5, 1.5, 61), -0.0, np.nan]
    m_inv = np.linalg.inv(mixer(P))
    w = np.random.default_rng(3).normal(0, 1, (4, 20)) * np.array([[0.3], [2e-3], [2e-3], [2e-4]])
    cases = [
        (fk._square_reachable, rm.square_reachable, (x, lo, hi)),
        (fk._saturate_square, rm.saturate_square, (x, lo, hi)),
        (fk._duty_of_rotor_thrust, rm.duty_of_rotor_thrust, (f, c1, c2)),
        (fk._thrust_bound_of_tilt, rm.thrust_bound_of_tilt, (c, t_min, t_max, P.inverted_thrust_order)),
    ]
    for compiled, numpy_fn, (arr, *rest) in cases:
        whole = numpy_fn(arr, *rest)
        one_by_one = np.array([compiled(v, *rest) for v in arr])
        assert np.array_equal(whole, one_by_one, equal_nan=True), numpy_fn.__name__
    whole = np.stack(rm.squares_of_wrench(m_inv, *w))
    one_by_one = np.array([fk._squares_of_wrench(m_inv, *w[:, i]) for i in range(w.shape[1])]).T
    assert np.array_equal(whole, one_by_one)
    # the saturation is S_Omega's clip, and the rewritten (5.3) keeps T+ exact upright
    assert np.array_equal(rm.saturate_square(x, lo, hi), np.clip(x, lo, hi), equal_nan=True)
    assert np.all(rm.thrust_bound_of_tilt(np.array([0.0, 0.3, 1.0, 2.0]), t_min, t_max, 2) == t_max)
