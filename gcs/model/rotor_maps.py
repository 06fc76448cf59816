"""The formulas of the rotor maps, written once for two callers: `gcs.model.rotors`
applies them to whole NumPy arrays, and `gcs.flatness_kernel` compiles the same
functions with numba and applies them to one sample at a time, fused into its loop
(issue 15). So each function uses only operations that mean the same on a float and
on an array, elementwise (arithmetic, comparisons, `&`, np.sqrt, np.minimum,
np.maximum: NaN in, NaN out, as np.clip), calls no other function of this module (a
plain Python function cannot be called from numba code) and imports nothing heavy.
Vehicle numbers come in as arguments, from `gcs.model.params`.

The AOT build hashes this file with the kernel's (`gcs.kernels.DEPENDS`), but numba's
JIT cache only watches `gcs/flatness_kernel.py`: after editing a formula here, run
`python -m gcs.aot flatness` and touch that file (or clear its __pycache__).
"""

from __future__ import annotations

import numpy as np

SQ_LO_SLACK = 1e-9  # (rad/s)^2 below omega_min^2 still counted as reachable
SQ_HI_SLACK = 1e-12  # relative: above omega_max^2 still counted as reachable


def squares_of_wrench(m_inv, T, tau_x, tau_y, tau_z):
    """(2.11) inverted: the four Omega_i^2 = (M^-1 [T, tau])_i, M^-1 a (4, 4) array;
    T and the torques floats or arrays of one shape. May be negative when the wrench
    is unreachable."""
    return (
        m_inv[0, 0] * T + m_inv[0, 1] * tau_x + m_inv[0, 2] * tau_y + m_inv[0, 3] * tau_z,
        m_inv[1, 0] * T + m_inv[1, 1] * tau_x + m_inv[1, 2] * tau_y + m_inv[1, 3] * tau_z,
        m_inv[2, 0] * T + m_inv[2, 1] * tau_x + m_inv[2, 2] * tau_y + m_inv[2, 3] * tau_z,
        m_inv[3, 0] * T + m_inv[3, 1] * tau_x + m_inv[3, 2] * tau_y + m_inv[3, 3] * tau_z,
    )


def square_reachable(sq, lo, hi):
    """S_Omega's range test on a squared rotor speed: omega_min^2 = lo <= sq <= hi =
    omega_max^2, with a rounding slack at each end."""
    return (sq >= lo - SQ_LO_SLACK) & (sq <= hi * (1 + SQ_HI_SLACK))


def saturate_square(sq, lo, hi):
    """S_Omega on a squared rotor speed: sq clipped to [lo, hi] = [omega_min^2,
    omega_max^2]."""
    return np.minimum(np.maximum(sq, lo), hi)


def duty_of_rotor_thrust(f, c1, c2):
    """Per-rotor thrust f [N] to PWM duty in [0, 1]: the positive root of Table A.1's
    T(d) = c1 d + c2 d^2 = 4 f, the thrust of all four rotors at duty d (4.1)."""
    total = 4.0 * np.maximum(f, 0.0)
    d = (-c1 + np.sqrt(c1 * c1 + 4.0 * c2 * total)) / (2.0 * c2)
    return np.minimum(np.maximum(d, 0.0), 1.0)


def thrust_bound_of_tilt(c, t_minus, t_plus, n):
    """T_max of (5.3) with c = cos(alpha) = (R z_B) . z_G (see
    `gcs.model.rotors.thrust_upper_bound` for the erratum): T+ upright (c >= 0);
    upside down T- + (T+ - T-) sin^(2n)(alpha), written as T+ - (T+ - T-)(1 -
    sin^(2n)(alpha)), which is T+ exactly at c >= 0 (sin^(2n) = 1 there), so no
    branch is needed."""
    c_down = np.minimum(np.maximum(c, -1.0), 0.0)
    sin2n = (1.0 - c_down * c_down) ** n
    return t_plus - (t_plus - t_minus) * (1.0 - sin2n)
