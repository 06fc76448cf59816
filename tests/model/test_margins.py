"""Attitude-loop margins with the rotor dynamics (gcs.model.margins) for the firmware's
named SE(3) gain sets (their one source, firmware/shared/facts.toml, which fc_params.c
takes through the generated fc_shared.h, so the numbers quoted there are checked), the
Thesis erratum on the units of 5.3's Kw, and S_tau as in C."""

import numpy as np
import pytest

from gcs import facts
from gcs.model import get_params
from gcs.model.margins import attitude_margins, closed_loop_stable
from gcs.model.rotors import torque_limits


def gain_sets():
    return {name: list(v) for name, v in facts.GAIN_SETS.items()}


def test_default_gains_have_margins_on_the_dc_rotors():
    sets = gain_sets()
    kp, kv, kr, kw = sets["dc-rotors"]
    p = get_params("crazyflie2")
    assert facts.DEFAULT_GAIN_SET == "dc-rotors"  # the default of both parameter sets
    for axis in (0, 1, 2):
        m = attitude_margins(kr, kw, p.inertia_diag[axis], "model-following")
        assert m["stable"]
        assert m["phase_margin_deg"] > 38 and m["gain_margin_db"] > 10, m
    m = attitude_margins(kr, kw, p.inertia_diag[0], "model-following")
    assert m["phase_margin_deg"] == pytest.approx(43.7, abs=0.5)  # as quoted in fc_params.h
    assert m["gain_margin_db"] == pytest.approx(15.6, abs=0.3)
    # the same gains on the static map (4.1) alone: the slow DC rotors destabilise them
    assert not closed_loop_stable(kr, kw, p.inertia_diag[0], "dc-open-loop")


def test_thesis_kw_units_erratum():
    """5.3's Kw = 0.00025: SI needs rotors faster than Kw / KR = 4.2 ms; per deg/s
    (0.0143 SI) a 15 ms lag is stable without delay. On the DC rotors neither is."""
    I = get_params("crazyflie2").inertia_diag[0]
    kr, kw_si = 0.06, 0.00025
    kw_deg = gain_sets()["thesis-5.3"][3]
    assert kw_deg == pytest.approx(kw_si * 180 / np.pi)
    assert closed_loop_stable(kr, kw_si, I, "lag", delay=0.0, tau=0.004)
    assert not closed_loop_stable(kr, kw_si, I, "lag", delay=0.0, tau=0.0045)
    assert closed_loop_stable(kr, kw_deg, I, "lag", delay=0.0, tau=0.015)
    assert closed_loop_stable(kr, kw_deg, I, "lag", delay=0.0, tau=0.2)
    for kw in (kw_si, kw_deg):
        assert not closed_loop_stable(kr, kw, I, "dc-open-loop")


def test_s_tau_from_rotor_limits_as_in_c():
    p = get_params("crazyflie2")
    lim = torque_limits(p)
    delta = p.thrust_margin * (p.omega_max**2 - p.omega_min**2)
    assert lim[0] == pytest.approx(4 * p.k * p.arm / np.sqrt(2) * delta)  # fc_sat_torque_limits
    assert lim[2] == pytest.approx(4 * p.b * delta)
    assert 5e-4 < lim[0] < 1e-3  # what test_power.c checks on the C side
