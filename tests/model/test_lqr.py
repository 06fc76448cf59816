"""Tait-Bryan LQR family (gcs.model.lqr): (5.6)-(5.11), (B.14)-(B.20)."""

from __future__ import annotations

import numpy as np
import pytest

from gcs.model import lqr
from gcs.model.params import PARAM_SETS, get_params
from gcs.model.discretize import discretize


def _closed_loop_radius(A, B, K, h):
    Phi, Gam, _ = discretize(A, B, np.zeros(A.shape[0]), h)
    return np.abs(np.linalg.eigvals(Phi - Gam @ K)).max()


def test_hover_lqr_and_lqri_are_stabilising():
    A, B = lqr.truncated_hover()
    g = lqr.gains(h=0.002)
    assert g["lqr"].shape == (4, 8) and g["lqri"].shape == (4, 12)
    assert _closed_loop_radius(A, B, g["lqr"], 0.002) < 1.0
    Ae, Be = lqr.extended(A, B)
    assert _closed_loop_radius(Ae, Be, g["lqri"], 0.002) < 1.0
    # without the feedback the double integrators sit on the unit circle
    assert _closed_loop_radius(A, B, np.zeros((4, 8)), 0.002) >= 1.0 - 1e-12


def test_finite_horizon_recursion_tends_to_the_riccati_gain():
    A, B = lqr.truncated_hover()
    h = 0.002
    Phi, Gam, _ = discretize(A, B, np.zeros(8), h)
    N = 6000
    Ks = lqr.finite_horizon([Phi] * N, [Gam] * N, lqr.Q_5_2, lqr.R_5_2, lqr.Q_5_2)
    K_inf = lqr.dlqr(A, B, lqr.Q_5_2, lqr.R_5_2, h)
    assert np.allclose(Ks[0], K_inf, rtol=1e-3, atol=1e-6)
    assert not np.allclose(Ks[-1], K_inf, rtol=1e-2, atol=1e-6)  # the horizon's end differs


def test_linearisation_about_hover_matches_the_closed_form():
    A0, B0 = lqr.truncated_hover()
    A1, B1 = lqr.truncated_at(np.zeros(3), np.zeros(3), lqr.hover_thrust())
    assert np.allclose(A0, A1, atol=1e-5) and np.allclose(B0, B1, rtol=1e-5)


@pytest.mark.parametrize("name", PARAM_SETS)
def test_the_parameter_sets_default_gains_are_the_scipy_gains(name):
    """facts.toml's [params.vehicles.*.lqr] (fc_params' lqr_k, lqri_k) carries
    gcs.model.lqr's gains for the set's costs at 1 kHz, to the 7 digits printed by
    `python -m gcs.model.lqr`; test_lqr.c checks the C recursion reaches them."""
    table = get_params(name).lqr
    expected = lqr.default_gain_rows(name)
    for key in ("k", "ki"):
        assert [("[" + ", ".join(lqr._toml_float(v) for v in row) + "],") for row in table[key]] == expected[key]


def test_dc_rotor_costs_keep_the_attitude_loop_margins():
    from gcs.model.margins import attitude_margins
    from gcs.model.params import get_params

    I = get_params("crazyflie2").inertia_diag[0]
    thesis = lqr.gains(h=lqr.FIRMWARE_H, cost="thesis-5.2")["lqr"]
    dc = lqr.gains(h=lqr.FIRMWARE_H, cost="dc-rotors")["lqr"]
    m_thesis = attitude_margins(thesis[1, 2], thesis[1, 5], I)
    m_dc = attitude_margins(dc[1, 2], dc[1, 5], I)
    assert m_thesis["phase_margin_deg"] < 25 < 45 < m_dc["phase_margin_deg"]
    assert m_dc["gain_margin_db"] > 10


def test_gain_parameters_round_trip_and_unknown_cost():
    o = lqr.param_overrides(cost="thesis-5.2")
    assert len(o["lqr_k"].split(",")) == 32 and len(o["lqri_k"].split(",")) == 48
    K = np.array([float(v) for v in o["lqr_k"].split(",")]).reshape(4, 8)
    assert np.allclose(K, lqr.gains(h=0.001, cost="thesis-5.2")["lqr"], rtol=1e-8)
    import pytest

    with pytest.raises(ValueError, match="unknown LQR cost set"):
        lqr.costs("nope")
