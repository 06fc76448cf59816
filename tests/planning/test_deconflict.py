"""Separation over time (gcs.planning.deconflict, issue 14): the scaled separation of
the ellipsoid, a crossing resolved by a delay at a hold point with the geometry kept,
and a conflict no delay resolves reported below 1.0."""

from types import SimpleNamespace

import numpy as np

from gcs.mission import Separation
from gcs.planning import deconflict as dc
from gcs.trajectory import Trajectory, hermite_piece

SEP = Separation(0.3, 0.6)


def _leg(a, b, T):
    s = np.zeros((4, 4))
    e = np.zeros((4, 4))
    s[0, :3], e[0, :3] = a, b
    return hermite_piece(s, e, T)


def _hold(p, T):
    c = np.zeros((4, 8))
    c[:3, 0] = p
    return c, T


def _plan(name, points, T=4.0):
    """Rest at each point, a rest-to-rest leg between them (rests at every point)."""
    durs, coeffs = [], []
    for a, b in zip(points, points[1:]):
        durs.append(T)
        coeffs.append(_leg(np.array(a, float), np.array(b, float), T))
    traj = Trajectory(np.array(durs), np.array(coeffs))
    return SimpleNamespace(id=name, trajectory=traj, rests=list(range(len(points))), holds={})


def test_scaled_separation_is_the_ellipsoid():
    assert dc.scaled_separation([0.3, 0.0, 0.0], 0.3, 0.6) == 1.0
    assert dc.scaled_separation([0.0, 0.0, 0.6], 0.3, 0.6) == 1.0
    assert np.isclose(dc.scaled_separation([0.0, 0.15, 0.3], 0.3, 0.6), np.sqrt(0.5))
    assert SEP.scaled([0.0, 0.3, 0.0]) == 1.0


def test_crossing_is_resolved_by_a_delay_keeping_the_path():
    a = _plan("a", [(0, 2, 1), (4, 2, 1), (4, 4, 1)])
    b = _plan("b", [(2, 0, 1), (2, 4, 1), (0, 4, 1)])  # both cross (2, 2, 1) at t = 2
    before = dc.check([a.trajectory, b.trajectory], SEP, 2.0)
    assert before["min_scaled_separation"] < 0.1
    path_b = b.trajectory.evaluate(np.linspace(0, b.trajectory.duration, 400), 0)[0, :, :3]
    rep = dc.deconflict([a, b], SEP, 2.0)
    assert rep["min_scaled_separation"] >= 1.0
    assert rep["before"] == before["min_scaled_separation"]
    after = dc.check([a.trajectory, b.trajectory], SEP, 2.0)
    assert after["min_scaled_separation"] == rep["min_scaled_separation"]
    delayed = [p for p in (a, b) if p.holds]
    assert len(delayed) == 1 and rep["delays_s"][delayed[0].id] > 0
    # the delayed vehicle flies the same path: every original point is on the new one
    q = b if b.holds else a
    orig = path_b if q is b else a.trajectory.evaluate(np.linspace(0, 8, 400), 0)[0, :, :3]
    new = q.trajectory.evaluate(np.linspace(0, q.trajectory.duration, 4000), 0)[0, :, :3]
    gap = np.linalg.norm(orig[:, None] - new[None], axis=2).min(axis=1)
    assert gap.max() < 0.01


def test_a_vehicle_parked_on_the_other_path_cannot_be_resolved():
    c, T = _hold((2.0, 2.0, 1.0), 1.0)  # a vehicle without jobs hovers on b's only path
    a = SimpleNamespace(id="a", trajectory=Trajectory(np.array([T]), np.array([c])), rests=[0, 1], holds={})
    b = _plan("b", [(2, 0, 1), (2, 4, 1)])
    rep = dc.deconflict([a, b], SEP, 2.0)
    assert rep["min_scaled_separation"] < 1.0
