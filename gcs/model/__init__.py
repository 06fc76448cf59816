"""Vehicle models of thesis chapter 2: parameters, rotations, rotor maps, rigid-body
dynamics (quaternion Newton-Euler and Tait-Bryan Euler-Lagrange), the DC rotor model,
linearisation, controllability and discretisation."""

from gcs.model.params import VehicleParams, get_params, PARAM_SETS

__all__ = ["VehicleParams", "get_params", "PARAM_SETS"]
