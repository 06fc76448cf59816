"""Tait-Bryan LQR family of thesis 5.2 and B.3: the truncated attitude-and-elevation model
(5.6)-(5.7) from the linearisation (A.62), discretised with zero-order hold (2.59)-(2.60),
the infinite-horizon gain (B.14)-(B.16) by scipy's discrete Riccati solver, the extended
model with integral states (5.8)-(5.11), and the finite-horizon recursion (B.17)-(B.20).

States x = [z, z_dot, phi, theta, psi, phi_dot, theta_dot, psi_dot], inputs u = [T, tau].
Errors x~ = x_r - x, u~ = u_r - u; the law u~ = -K x~ is applied as u = u_r + K x~ (the
flight core's fc_lqr.c reads K row-major from its parameters, lqr_k / lqri_k).
Cost matrices of the simulation study in 5.2 (Q, R; Q_i for LQRiAW).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_discrete_are

from gcs.model.discretize import discretize
from gcs.model.linearize import hover_tait_bryan, numerical_jacobian
from gcs.model.params import get_params
from gcs.model.rigid_body import tait_bryan_dynamics

STATES = [2, 5, 6, 7, 8, 9, 10, 11]  # z, z_dot, eta, eta_dot of the 12-state (A.61)
R_5_2 = np.diag([1e3, 1e7, 1e7, 1e7])
Q_5_2 = np.diag([1e4, 1e3, 1e2, 1e2, 1e2, 10.0, 10.0, 10.0])
QI_5_2 = np.diag([1e4, 1e3, 1e2, 1e2, 1e2, 10.0, 10.0, 10.0, 1e5, 1e3, 1e3, 1e3])
# Costs for the DC rotors of Table A.2 behind the model-following rotor control
# (fc_rotor_ctrl.h, wn 80 rad/s): with 5.2's costs the roll/pitch loop crosses over at
# 52 rad/s with 21 deg of phase margin (gcs.model.margins); torques punished 3x more
# and the rates 10x less give 49 deg / 14 dB (LQR) and 43 deg (LQRi without its
# integral). The costs and the firmware's default gains (fc_params lqr_k, lqri_k: these
# at 1 kHz) are the parameter set's, firmware/shared/facts.toml [params.vehicles.*.lqr].
_LQR_DC = get_params("crazyflie2").lqr
R_DC = np.diag(_LQR_DC["r"])
Q_DC = np.diag(_LQR_DC["q"])
QI_DC = np.diag(_LQR_DC["qi"])
COSTS = {"thesis-5.2": (Q_5_2, QI_5_2, R_5_2), "dc-rotors": (Q_DC, QI_DC, R_DC)}
DEFAULT_COSTS = "dc-rotors"
FIRMWARE_H = 0.001  # the core's tick
# (5.8): the integrated errors are z and eta (not their derivatives)
C_I = np.zeros((4, 8))
C_I[0, 0] = 1.0
C_I[1:4, 2:5] = np.eye(3)


def truncated_hover(params="crazyflie2", drag: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of (5.7) at hover: (A.62) without x, y and their rates."""
    A, B = hover_tait_bryan(params, drag)
    return A[np.ix_(STATES, STATES)], B[STATES]


def truncated_at(eta, eta_dot, thrust, params="crazyflie2", drag: bool = True):
    """(A, B) of (5.7) linearised about a reference attitude, rate and thrust (TV-LQR)."""
    x0 = np.zeros(12)
    x0[6:9], x0[9:12] = eta, eta_dot
    u0 = np.array([thrust, 0.0, 0.0, 0.0])
    A, B = numerical_jacobian(lambda x, u: tait_bryan_dynamics(x, u, params, drag), x0, u0)
    return A[np.ix_(STATES, STATES)], B[STATES]


def extended(A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(5.10): A_e = [[A, 0], [C_i, 0]], B_e = [[B], [0]] for x_e = [x~, x_i]."""
    Ae = np.zeros((12, 12))
    Ae[:8, :8] = A
    Ae[8:, :8] = C_I
    Be = np.zeros((12, 4))
    Be[:8] = B
    return Ae, Be


def dlqr(A, B, Q, R, h: float) -> np.ndarray:
    """K of (B.16) for the ZOH discretisation (2.59)-(2.60) of (A, B) at period h."""
    Phi, Gam, _ = discretize(A, B, np.zeros(A.shape[0]), h)
    S = solve_discrete_are(Phi, Gam, Q, R)  # (B.15)
    return np.linalg.solve(R + Gam.T @ S @ Gam, Gam.T @ S @ Phi)


def finite_horizon(As, Bs, Q, R, QN) -> list[np.ndarray]:
    """(B.19)-(B.20): S_N = Q_N, S_k = A^T S A - A^T S B (B^T S B + R)^-1 B^T S A + Q with
    S = S_{k+1}; K_k = (R + B^T S_{k+1} B)^-1 B^T S_{k+1} A_k. As, Bs: discrete (A_k, B_k)
    for k = 0..N-1; returns K_0..K_{N-1}."""
    S = QN
    Ks = [None] * len(As)
    for k in range(len(As) - 1, -1, -1):
        A, B = As[k], Bs[k]
        K = np.linalg.solve(R + B.T @ S @ B, B.T @ S @ A)
        S = A.T @ S @ A - A.T @ S @ B @ K + Q
        Ks[k] = K
    return Ks


def costs(name: str = "thesis-5.2") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Q, Q_i, R) of a named cost set (COSTS)."""
    if name not in COSTS:
        raise ValueError(f"unknown LQR cost set {name!r} ({', '.join(COSTS)})")
    return COSTS[name]


def gains(params="crazyflie2", h: float = 0.002, cost: str = "thesis-5.2") -> dict[str, np.ndarray]:
    """The hover TI-LQR (4 x 8) and LQRi (4 x 12) gains with a named cost set (5.2's by
    default)."""
    Q, QI, R = costs(cost)
    A, B = truncated_hover(params)
    Ae, Be = extended(A, B)
    return {"lqr": dlqr(A, B, Q, R, h), "lqri": dlqr(Ae, Be, QI, R, h)}


def param_overrides(params="crazyflie2", h: float = FIRMWARE_H, cost: str = DEFAULT_COSTS) -> dict[str, str]:
    """The gains as SITL --param values (lqr_k, lqri_k: row-major, comma-separated;
    parsed and bounded by fc_lqr_parse_gains)."""
    g = gains(params, h, cost)
    return {f"{k}_k": ",".join(f"{v:.9g}" for v in g[k].ravel()) for k in g}


def _toml_float(v: float) -> str:
    s = f"{v:.7g}"
    return s if any(c in s for c in ".e") else s + ".0"


def default_gain_rows(params="crazyflie2", h: float = FIRMWARE_H, cost: str = DEFAULT_COSTS) -> dict[str, list[str]]:
    """The default gains, 7 significant digits, as the rows of facts.toml's
    [params.vehicles.*.lqr] k and ki (regenerate with `python -m gcs.model.lqr`);
    tests/model/test_lqr.py checks the parameter set's against these."""
    g = gains(params, h, cost)
    out = {}
    for key, k in (("k", "lqr"), ("ki", "lqri")):
        K = np.where(np.abs(g[k]) < 1e-9 * np.abs(g[k]).max(), 0.0, g[k])  # Riccati round-off
        out[key] = ["[" + ", ".join(_toml_float(v) for v in row) + "]," for row in K]
    return out


def hover_thrust(params="crazyflie2") -> float:
    return get_params(params).weight


if __name__ == "__main__":
    for key, rows in default_gain_rows().items():
        print(f"{key} = [", *(f"    {r}" for r in rows), "]", sep="\n")
