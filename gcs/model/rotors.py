"""Rotor maps and saturations.

Rotor numbering (from the signs of (2.9)): 1 front-right, 2 back-right, 3 back-left,
4 front-left, with rotors 1 and 3 spinning so that their drag torque is -b Omega^2
about z_B and rotors 2 and 4 +b Omega^2 (A.4).

The formulas of the inverse mixer, S_Omega, the duty map and (5.3) are
`gcs.model.rotor_maps`'s: the functions here apply them to arrays, and the flatness
kernel compiles the same ones into its loops.
"""

from __future__ import annotations

import numpy as np

from gcs.model import rotor_maps
from gcs.model.params import VehicleParams, get_params


def mixer(params: "VehicleParams | str", configuration: str | None = None) -> np.ndarray:
    """M with [T, tau_x, tau_y, tau_z] = M Omega^2: (2.9) for "x", (2.10) for "+",
    (2.11). Both are invertible when k, l, b != 0."""
    p = get_params(params)
    cfg = configuration or p.configuration
    k, l, b = p.k, p.arm, p.b
    if cfg == "x":
        s = k * l / np.sqrt(2.0)
        return np.array(
            [
                [k, k, k, k],
                [-s, -s, s, s],
                [-s, s, s, -s],
                [-b, b, -b, b],
            ]
        )
    if cfg == "+":
        # (2.10): x_B along the arm of rotor 1, rotors counted as in the x frame
        # turned by 45 degrees: 1 front, 2 right, 3 back, 4 left.
        return np.array(
            [
                [k, k, k, k],
                [0.0, -k * l, 0.0, k * l],
                [-k * l, 0.0, k * l, 0.0],
                [-b, b, -b, b],
            ]
        )
    raise ValueError(f"unknown rotor configuration {cfg!r} (expected 'x' or '+')")


def wrench_from_rotor_speeds(omega: np.ndarray, params, configuration=None) -> np.ndarray:
    """[T, tau] (..., 4) from rotor speeds (..., 4)."""
    omega = np.asarray(omega, dtype=float)
    return (omega**2) @ mixer(params, configuration).T


def rotor_speeds_squared(wrench: np.ndarray, params, configuration=None) -> np.ndarray:
    """Omega^2 = M^-1 [T, tau] (..., 4); may be negative when the wrench is unreachable."""
    M_inv = np.linalg.inv(mixer(params, configuration))
    w = np.asarray(wrench, dtype=float)
    return np.stack(rotor_maps.squares_of_wrench(M_inv, w[..., 0], w[..., 1], w[..., 2], w[..., 3]), axis=-1)


def rotor_speeds(wrench: np.ndarray, params, configuration=None) -> tuple[np.ndarray, np.ndarray]:
    """(Omega, reachable): rotor speeds for a wrench after S_Omega, and whether every
    rotor's unsaturated speed was inside [omega_min, omega_max]."""
    sq, reachable = saturate_squares(rotor_speeds_squared(wrench, params, configuration), params)
    return np.sqrt(sq), reachable


def saturate_squares(sq: np.ndarray, params, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """S_Omega applied to squared rotor speeds (the rotors lie along `axis`): (the
    squares clipped to [omega_min^2, omega_max^2], whether every rotor was inside)."""
    p = get_params(params)
    lo, hi = p.omega_min**2, p.omega_max**2
    reachable = np.all(rotor_maps.square_reachable(sq, lo, hi), axis=axis)
    return rotor_maps.saturate_square(sq, lo, hi), reachable


def rotor_thrust_to_duty(f: np.ndarray, params) -> np.ndarray:
    """Per-rotor thrust [N] to PWM duty cycle in [0, 1]: the inverse of Table A.1's
    T(d) = c1 d + c2 d^2, which is the thrust of all four rotors at duty d."""
    p = get_params(params)
    c1, c2 = p.duty_to_thrust
    return rotor_maps.duty_of_rotor_thrust(np.asarray(f, dtype=float), c1, c2)


def duty_to_rotor_thrust(d: np.ndarray, params) -> np.ndarray:
    p = get_params(params)
    c1, c2 = p.duty_to_thrust
    d = np.asarray(d, dtype=float)
    return (c1 * d + c2 * d * d) / 4.0


def wrench_to_duty(wrench: np.ndarray, params, configuration=None) -> np.ndarray:
    """The open-loop chain (4.1): d = M_d->T^-1(M_Omega^2->T(M_Omega^2->tau^-1 [T, tau])),
    with S_Omega applied to the rotor speeds."""
    p = get_params(params)
    omega, _ = rotor_speeds(wrench, p, configuration)
    return rotor_thrust_to_duty(p.k * omega**2, p)


def thrust_limits(params) -> tuple[float, float]:
    """(T_min, T_max) of (5.2): a margin epsilon of the squared-speed range at each end,
    so that a saturated thrust still leaves room for torques.

    Thesis erratum: (5.2) as printed, 0 <= eps 4 k Omega_min^2 < 4 k Omega_min^2 = T_min <
    T_max = (1 - eps) 4 k Omega_max^2, makes T_min = 0 when Omega_min = 0, which the text
    just before says destroys controllability. We apply the margin to both ends."""
    p = get_params(params)
    lo, hi = 4 * p.k * p.omega_min**2, 4 * p.k * p.omega_max**2
    margin = p.thrust_margin * (hi - lo)
    return lo + margin, hi - margin


def thrust_upper_bound(z_body_world_z: np.ndarray, params) -> np.ndarray:
    """T_max of (5.3) as a function of the attitude.

    Thesis erratum: (5.3) switches on "the sign of alpha = arccos(R . z_B)", but an arccos
    is never negative. What the figure and the text mean is whether the body z axis
    points up (cos(alpha) = (R z_B) . z_G > 0): upright, T_max = T+; upside down,
    T_max = T- + (T+ - T-) sin^(2n)(alpha), which falls to T- when fully inverted so the
    vehicle cannot drive itself into the floor. T- is taken as T_min."""
    p = get_params(params)
    t_minus, t_plus = thrust_limits(p)
    return rotor_maps.thrust_bound_of_tilt(np.asarray(z_body_world_z, dtype=float), t_minus, t_plus,
                                           p.inverted_thrust_order)


def saturate_thrust(T: np.ndarray, z_body_world_z: np.ndarray, params) -> np.ndarray:
    """S_T: T clipped to [T_min, T_max(attitude)], (5.2)-(5.3)."""
    t_min, _ = thrust_limits(params)
    return np.clip(T, t_min, thrust_upper_bound(z_body_world_z, params))


def torque_limits(params, configuration=None) -> np.ndarray:
    """tau_max per axis for S_tau: the torque that moves every rotor's Omega^2 by the
    margin epsilon of (5.2) away from the hover share, one axis at a time."""
    p = get_params(params)
    delta = p.thrust_margin * (p.omega_max**2 - p.omega_min**2)
    M = mixer(p, configuration)
    return np.abs(M[1:]).sum(axis=1) * delta


def saturate_torque(tau: np.ndarray, params, configuration=None) -> np.ndarray:
    """S_tau: each torque clipped to [-tau_max, tau_max]."""
    lim = torque_limits(params, configuration)
    return np.clip(tau, -lim, lim)
