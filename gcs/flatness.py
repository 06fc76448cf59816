"""Differential flatness of the quaternion Newton-Euler model, thesis section 3.1:
from the flat outputs (position and its derivatives to 4th order, ZYX yaw and its
first two derivatives) to attitude, body rates, body angular accelerations, thrust,
torques (3.7)-(3.30), and through the rotor maps to rotor speeds and PWM duty (4.1),
with the limits (5.2)-(5.3). One compiled call (`gcs.flatness_kernel`): a pass over
the samples, then one over their rotor values; drag is not part of the flat model
(3.11).

Thesis erratum: three misprints, each caught by a test in tests/test_flatness.py:
- (3.24) prints "v - z_B . v"; the projection needs (z_B . v) z_B.
- (3.27)-(3.28) differentiate R omega_B with a term ([omega]x R) omega; with
  R_dot = R [omega_B]x (3.5) that term is R (omega_B x omega_B) = 0. The derivative
  of [x_B y_C z_G] eta_dot is phi_dot (omega_G x x_B) + theta_dot psi_dot (z_G x y_C);
  the print has phi_dot twice.
- (3.29) prints a31 omega_x + a32 omega_y; the accelerations alpha_x, alpha_y belong
  there, as in (3.18) the rates did.
Near-singular samples (free fall, where z_B is undefined; y_C parallel to z_B, where
x_B is; cos(theta) = 0, where [x_B y_C z_G] is not invertible) are flagged in
`singular` and given finite values, never NaN.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from gcs import flatness_flags as flags_
from gcs.model.params import get_params
from gcs.model.rotors import mixer, thrust_limits


_KERNELS = None


def _kernels():
    """The fused kernel, loaded on first use (ahead-of-time build or numba JIT)."""
    global _KERNELS
    if _KERNELS is None:
        from gcs.kernels import load

        _KERNELS = load("flatness")
    return _KERNELS


@functools.lru_cache(maxsize=16)
def _constants(p, configuration) -> tuple:
    """The kernel's vehicle arguments after pos and yaw: mass, gravity, inertia; then
    M^-1 of (2.11), omega_min^2, omega_max^2, k, Table A.1's c1, c2, T_min and T_max
    of (5.2), n of (5.3) (max_rate goes between the two groups). Cached: inverting M
    and building the arrays took 11 us a call, the lookup takes 1 us."""
    t_min, t_max = thrust_limits(p)
    c1, c2 = p.duty_to_thrust
    return ((float(p.mass), float(p.gravity), np.asarray(p.inertia_diag, float)),
            (np.ascontiguousarray(np.linalg.inv(mixer(p, configuration))), float(p.omega_min) ** 2,
             float(p.omega_max) ** 2, float(p.k), float(c1), float(c2), float(t_min), float(t_max),
             int(p.inverted_thrust_order)))


@dataclass
class FlatStates:
    rotation: np.ndarray  # (N, 3, 3) body to world
    quaternion: np.ndarray  # (N, 4) w, x, y, z; continuous in sign along the samples
    omega: np.ndarray  # (N, 3) body rates [rad/s]
    alpha: np.ndarray  # (N, 3) body angular accelerations [rad/s^2]
    euler_rates: np.ndarray  # (N, 3) phi_dot, theta_dot, psi_dot
    thrust: np.ndarray  # (N,) [N]
    thrust_rate: np.ndarray  # (N,) [N/s]
    torque: np.ndarray  # (N, 3) body [N m]
    rotor_speed: np.ndarray  # (N, 4) [rad/s], after S_Omega
    pwm: np.ndarray  # (N, 4) duty cycle in [0, 1]
    feasible: np.ndarray  # (N,) bool
    singular: np.ndarray  # (N,) bool
    reasons: dict  # name -> (N,) bool: which limit each sample broke


def flat_states(
    pos: np.ndarray,
    yaw: np.ndarray,
    params="crazyflie2",
    configuration: str | None = None,
    max_body_rate: float | None = None,
) -> FlatStates:
    """pos: (5, N, 3) position and derivatives 0..4; yaw: (3, N) yaw and derivatives
    0..2 (ZYX yaw, (3.9)-(3.10)). max_body_rate [rad/s] optionally bounds |omega|.

    (3.7)-(3.30) run as one fused compiled loop over the samples
    (`gcs.flatness_kernel`), and in the same compiled call the rotor maps (2.11),
    S_Omega, (4.1) and the limits (5.2)-(5.3): `gcs.model.rotor_maps`'s formulas,
    which `gcs.model.rotors` applies to whole arrays."""
    fk = _kernels()
    p = get_params(params)
    P = np.asarray(pos, dtype=float)  # any strides: the kernel reads in place
    yaw = np.asarray(yaw, dtype=float)
    if P.ndim != 3 or P.shape[0] < 5 or P.shape[2] != 3 or yaw.ndim != 2 or yaw.shape[0] < 3 or yaw.shape[1] != P.shape[1]:
        raise ValueError(f"flat outputs: pos must be (5, N, 3) and yaw (3, N), got {P.shape} and {yaw.shape}")
    body, rotors = _constants(p, configuration or p.configuration)
    rate = np.inf if max_body_rate is None else float(max_body_rate)
    R, q, w, a, eta, tau, thrust, tdot, speed, pwm, state, finite = fk.flat_kernel(P, yaw, *body, rate, *rotors)
    if not finite:
        raise ValueError("flat outputs must be finite (a NaN or inf in position or yaw derivatives)")
    names = ("singular", "rotor_speed", "thrust") + (() if max_body_rate is None else ("body_rate",))
    reasons = {name: state[flags_.REASON_ROWS[name]] for name in names}
    # every division has a guarded divisor, so finite inputs give finite outputs
    return FlatStates(rotation=R, quaternion=q, omega=w, alpha=a, euler_rates=eta, thrust=thrust,
                      thrust_rate=tdot, torque=tau, rotor_speed=speed, pwm=pwm, feasible=state[flags_.FEASIBLE],
                      singular=reasons["singular"], reasons=reasons)


def sample_times(duration: float, rate_hz: float) -> np.ndarray:
    """Times 0, 1/rate, ... and the end time itself."""
    if not rate_hz > 0:
        raise ValueError("rate must be > 0")
    t = np.arange(0.0, duration, 1.0 / rate_hz)
    return np.append(t, duration) if t.size == 0 or t[-1] < duration - 1e-12 else t


def preview(traj, rate_hz: float = 100.0, params="crazyflie2", configuration=None, max_body_rate=None):
    """(t, FlatStates) of a `gcs.trajectory.Trajectory` sampled at rate_hz."""
    t = sample_times(traj.duration, rate_hz)
    d = traj.evaluate(t, derivatives=4)
    return t, flat_states(d[:, :, :3], d[:3, :, 3], params, configuration, max_body_rate)
