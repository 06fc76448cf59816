"""Named vehicle parameter sets. Code never carries vehicle numbers as literals: it
asks for a set by name (`get_params("crazyflie2")`) and every benchmark and test says
which set it used.

The numbers have one source shared with the flight core: firmware/shared/facts.toml,
[params.vehicles.*] (read through gcs.facts; fc_params.c is generated from the same
tables). Sources of each value (docs/THESIS.md, "Parameters") are given there:
- mass 0.027 kg (4.7), (A.2); arm 0.046 m (A.4); k = 2.2e-8 N/(rad/s)^2 per rotor
  (A.2), from beta_2 / 4 of Table A.1; rotor speeds 0..2500 rad/s (4.2, 6.1).
- duty-cycle to total thrust T(d) = 0.35 d + 0.26 d^2, Table A.1.
- DC motor R, J+, J-, b, Kt, Ke, L of Table A.2 (units as identified in the thesis).
- inertia diag(16.57, 16.66, 29.26)e-6 kg m^2 and b/k = 0.006 m: published system
  identification of the Crazyflie 2.0 (the thesis gives no inertia tensor). The thesis
  itself estimates b = 1e-9 by a string experiment (A.4), about seven times larger:
  the `thesis` set keeps that value.
- drag: the thesis calls it small (2.13) and gives no number; 1e-2 kg/s per axis in
  the body frame (D11 = D22 < D33 by symmetry) is a small placeholder value.
- the rotor PID of Table 4.1 and the MRAC of Table 4.2 (gcs.model.rotor_control), the
  LQR costs and gains of gcs.model.lqr.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np

from gcs import facts
from gcs.errors import InputError


@dataclass(frozen=True)
class DCMotor:
    """Brushed DC rotor model of (2.41)-(2.47), Table A.2; U_max the PWM amplitude [V]
    of section 2.3. Values: facts.toml [params.vehicles.*.motor]."""

    R: float
    J_plus: float
    J_minus: float
    b: float
    Kt: float
    Ke: float
    L: float
    U_max: float


@dataclass(frozen=True)
class VehicleParams:
    name: str
    mass: float
    inertia_diag: tuple[float, float, float]
    arm: float
    k: float
    b: float
    omega_min: float
    omega_max: float
    drag_diag: tuple[float, float, float]
    duty_to_thrust: tuple[float, float]  # T(d) = c1 d + c2 d^2, Table A.1
    motor: DCMotor
    # model-following rotor control (firmware/src/fc_rotor_ctrl.c): designed response
    rotor_wn: float
    rotor_zeta: float
    gravity: float
    thrust_margin: float  # epsilon of (5.2)
    inverted_thrust_order: int  # n of (5.3)
    configuration: str
    rotor_control_h: float  # s, the closed-loop rotor control's period (Tables 4.1-4.2)
    # Read-only tables (left out of == and hash): Table 4.1 (K, Ti, Td, N, gamma, beta),
    # Table 4.2 (gamma_u, gamma_y, omega_m, xi_m, alpha), gcs.model.lqr's costs and gains
    # (q, qi, r, k, ki).
    rotor_pid: Mapping[str, float] = field(compare=False)
    rotor_mrac: Mapping[str, float] = field(compare=False)
    lqr: Mapping[str, list] = field(compare=False)

    @property
    def inertia(self) -> np.ndarray:
        return np.diag(self.inertia_diag)

    @property
    def drag(self) -> np.ndarray:
        return np.diag(self.drag_diag)

    @property
    def weight(self) -> float:
        return self.mass * self.gravity

    def with_(self, **changes) -> "VehicleParams":
        """A copy with some values changed (e.g. drag off for a test)."""
        return replace(self, **changes)


def _b_torque(v: dict) -> float:
    b = v["b_torque"]
    return b["over_k"] * v["k_thrust"] if isinstance(b, dict) else float(b)


def _from_facts(name: str, v: dict) -> VehicleParams:
    """A set's VehicleParams from its facts.toml table (gcs.facts.VEHICLES)."""
    vec3 = lambda key: tuple(float(x) for x in v[key])  # noqa: E731
    return VehicleParams(
        name=name, mass=v["mass"], inertia_diag=vec3("inertia"), arm=v["arm"], k=v["k_thrust"],
        b=_b_torque(v), omega_min=v["omega_min"], omega_max=v["omega_max"], drag_diag=vec3("drag"),
        duty_to_thrust=tuple(v["pwm"]), motor=DCMotor(**v["motor"]), rotor_wn=v["rotor_wn"],
        rotor_zeta=v["rotor_zeta"], gravity=v["gravity"], thrust_margin=v["sat_eps"],
        inverted_thrust_order=v["sat_n"], configuration=v["rotors"],
        rotor_control_h=v["rotor_ctrl_ticks"] * v["tick_us"] / 1e6,
        rotor_pid=MappingProxyType(dict(v["rotor_pid"])), rotor_mrac=MappingProxyType(dict(v["rotor_mrac"])),
        lqr=MappingProxyType(dict(v["lqr"])))


PARAM_SETS: dict[str, VehicleParams] = {name: _from_facts(name, v) for name, v in facts.VEHICLES.items()}


def get_params(name: "str | VehicleParams") -> VehicleParams:
    """The named parameter set; a `VehicleParams` is passed through unchanged."""
    if isinstance(name, VehicleParams):
        return name
    try:
        return PARAM_SETS[name]
    except KeyError:
        known = ", ".join(sorted(PARAM_SETS))
        raise InputError(f"unknown vehicle parameter set {name!r} (known: {known})") from None
