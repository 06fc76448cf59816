"""Recursive least squares with forgetting and constant-trace RLS (thesis 4.3,
(4.8)-(4.13)), estimating the rotor's pulse transfer function from voltage to current

    H_{U->I}(z) = (b1 z + b0) / (z^2 + a1 z + a0)                         (4.8)
    I_k = phi_k^T theta + e_k,  phi_k = [-I_{k-1}, -I_{k-2}, U_{k-1}, U_{k-2}]  (4.9)-(4.10)
    theta = [a1, a0, b1, b0]                                                (4.11)

The twin of firmware/src/fc_rls.c (tests/model/test_rotor_twins.py runs both on the same data).

Thesis erratum ((4.12), (4.13)): the parameter update is printed
theta_k = theta_{k-1} + eps_k P_k theta_{k-1} (and + eps_k K_k theta_{k-1}); the gain
multiplies the regressor, theta_k = theta_{k-1} + P_k phi_k eps_k (= K_k eps_k) (with the
printed form theta = 0 stays 0 for ever: tests/model/test_rotor_twins.py). And the covariance update
divides by 1 + phi^T P phi: with forgetting it is lambda + phi^T P phi (Ljung; the two
agree only at lambda = 1, and the printed one does not give P_k phi_k = K_k); we use
lambda in both algorithms.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gcs.facts import RLS_TABLE_4_4
from gcs.model.params import DCMotor, get_params
from gcs.model.rotor_control import zoh


@dataclass(frozen=True)
class RlsParams:
    """Table 4.4: delta (P0 = delta I), lambda; c1, c2 for the constant-trace form."""

    delta: float
    lam: float
    c1: float | None = None
    c2: float | None = None


# "rls" (4.12) and "ct-rls" (4.13), from firmware/shared/facts.toml [rls] (the core's
# fc_params.rls_rotor is "ct-rls" of the same table).
TABLE_4_4 = {name: RlsParams(delta=t["delta"], lam=t["lambda"], c1=t.get("c1"), c2=t.get("c2"))
             for name, t in RLS_TABLE_4_4.items()}


class Rls:
    """(4.12) (constant_trace False) or (4.13) (True), fixed size 4."""

    def __init__(self, p: RlsParams, theta0=None):
        self.p = p
        self.constant_trace = p.c1 is not None
        self.theta = np.zeros(4) if theta0 is None else np.array(theta0, float)
        self.P = p.delta * np.eye(4)

    def update(self, phi: np.ndarray, y: float) -> np.ndarray:
        p, P = self.p, self.P
        eps = y - phi @ self.theta
        Pphi = P @ phi
        den = p.lam + phi @ Pphi
        K = Pphi / den
        Pbar = (P - np.outer(Pphi, Pphi) / den) / p.lam
        if self.constant_trace:
            Pbar = p.c1 * Pbar / np.trace(Pbar) + p.c2 * np.eye(4)
        self.P = 0.5 * (Pbar + Pbar.T)
        self.theta = self.theta + K * eps
        return self.theta


def current_model(motor: DCMotor, J: float, h: float) -> np.ndarray:
    """theta = [a1, a0, b1, b0] of the ZOH equivalent of G_{U->I}(s) of (4.2),
    (1/L)(s + b/J) / (s^2 + (b/J + R/L) s + (b R + Kt Ke)/(L J)), with inertia J."""
    A = np.array([[-motor.b / J, motor.Kt / J], [-motor.Ke / motor.L, -motor.R / motor.L]])
    B = np.array([0.0, 1.0 / motor.L])
    Phi, Gam = zoh(A, B, h)
    C = np.array([0.0, 1.0])
    a1, a0 = -np.trace(Phi), np.linalg.det(Phi)
    # numerator of C (zI - Phi)^-1 Gam = C adj(zI - Phi) Gam / det
    b1 = C @ Gam
    adj_const = np.array([[-Phi[1, 1], Phi[0, 1]], [Phi[1, 0], -Phi[0, 0]]])
    b0 = C @ adj_const @ Gam
    return np.array([a1, a0, b1, b0])


def nominal_theta(params="crazyflie2", h: float = 0.002, spin: str = "up") -> np.ndarray:
    m = get_params(params).motor
    return current_model(m, m.J_plus if spin == "up" else m.J_minus, h)


def regressor(I_hist: tuple[float, float], U_hist: tuple[float, float]) -> np.ndarray:
    """(4.10) from (I_{k-1}, I_{k-2}) and (U_{k-1}, U_{k-2})."""
    return np.array([-I_hist[0], -I_hist[1], U_hist[0], U_hist[1]])
