"""Other parametrisations of 3.3: Bezier (3.42)-(3.43), sinusoid (3.44), smoothed point
holds (3.36)-(3.41), dynamic-obstacle blending (3.53)-(3.55)."""

import numpy as np
import pytest

from gcs.flatness import flat_states
from gcs.planning import bezier, dynamic_obstacles as dyn, sinusoid, smoothing
from gcs.trajectory import Trajectory


def test_bezier_cubic_and_polynomial_agree():
    rng = np.random.default_rng(0)
    b = rng.normal(0, 1, (4, 3))
    s = np.linspace(0, 1, 11)
    # Bernstein form written out independently of the de Casteljau recursion
    bern = ((1 - s) ** 3)[:, None] * b[0] + (3 * (1 - s) ** 2 * s)[:, None] * b[1] \
        + (3 * (1 - s) * s**2)[:, None] * b[2] + (s**3)[:, None] * b[3]
    np.testing.assert_allclose(bezier.cubic(b, s), bern, atol=1e-12)
    T = 2.5
    c = bezier.to_poly(b, T)
    coeffs = np.zeros((1, 4, 8))
    coeffs[0, :3] = c
    tr = Trajectory([T], coeffs)
    d = tr.evaluate(s * T, 4)
    np.testing.assert_allclose(d[0, :, :3], bern, atol=1e-12)
    assert np.abs(d[4]).max() == 0.0  # fourth derivative identically zero (thesis 3.3)
    np.testing.assert_allclose(d[1, 0, :3], 3 * (b[1] - b[0]) / T)  # tangent to the control polygon


def test_sinusoid_derivatives_match_finite_differences():
    s = sinusoid.Sinusoid(A=0.5, B=0.1, C=1.0, t0=0.3, omega=2.0, phi=0.4, duration=3.0)
    t = np.linspace(0.2, 2.8, 9)
    d = s.evaluate(t, 4)
    h = 1e-4
    for n in range(1, 5):
        fd = (s.evaluate(t + h, 4)[n - 1] - s.evaluate(t - h, 4)[n - 1]) / (2 * h)
        np.testing.assert_allclose(d[n], fd, rtol=1e-6, atol=1e-6)
    assert np.abs(d[4]).max() > 1.0  # non-zero snap, unlike Bezier
    tr = sinusoid.to_trajectory([s, None, None, None], pieces=12)
    tt = np.linspace(0, 3, 50)
    np.testing.assert_allclose(tr.evaluate(tt, 0)[0, :, 0], s.evaluate(tt, 0)[0], atol=1e-5)


def test_smoothing_filter_unit_gain_and_thesis_acceleration_bound():
    # steps within the unit cube, held 3 s each: the filter settles on each point
    pts = np.array([[0, 0, 0], [1, 1, 1], [0, 1, 0], [1, 0, 1.0]])
    t, d = smoothing.smooth_points(pts, [3, 3, 3, 3])
    for k in range(1, 4):
        i = int(round((3 * k) / smoothing.H_STEP)) - 1
        np.testing.assert_allclose(d[0, i], pts[k - 1], atol=1e-3)
    acc = np.linalg.norm(d[2], axis=1)
    assert acc.max() < 10.0  # (3.41)
    assert acc.max() > 1.0  # and the filter does move
    # derivative outputs are consistent with the position output (finite differences)
    h = smoothing.H_STEP
    fd = np.gradient(d[0, :, 0], h)
    assert np.abs(fd - d[1, :, 0]).max() < 0.05 * np.abs(d[1, :, 0]).max()
    # and flatness accepts the smoothed references (crazyflie2 parameter set)
    st = flat_states(d, np.zeros((3, len(t))), "crazyflie2")
    assert st.feasible.all()


def test_smoothing_needs_order_five():
    with pytest.raises(ValueError):
        smoothing.continuous_filter(n=3)


def test_dynamic_blending_corrected_and_printed_form_wrong():
    w = dyn.weight(np.array([0.0, 1.0, 0.5, 2.0]))
    np.testing.assert_allclose(w, [1.0, 0.0, 0.5, 0.0])
    eps = 1e-6
    assert abs((dyn.weight(eps) - dyn.weight(0.0)) / eps) < 1e-4
    assert abs((dyn.weight(1.0) - dyn.weight(1.0 - eps)) / eps) < 1e-4
    p = np.column_stack([np.linspace(-2, 2, 41), np.zeros(41), np.ones(41)])
    C = np.array([[0.0, 0.0, 1.0]])
    f0 = np.zeros_like(p)  # obstacle has not moved yet
    np.testing.assert_allclose(dyn.blend(p, f0, C, 0.5), p)
    assert np.abs(dyn.printed_blend(p, f0, C, 0.5) - p).max() > 0.5  # printed (3.55) moves it anyway
    f = np.tile([0.0, 0.3, 0.0], (41, 1))
    out = dyn.blend(p, f, C, 0.5)
    i0 = 20  # the point of C
    np.testing.assert_allclose(out[i0], p[i0] + f[i0])
    far = np.abs(p[:, 0]) > 0.5
    np.testing.assert_allclose(out[far], p[far])
