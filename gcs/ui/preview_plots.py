"""uPlot charts of the flatness preview: thrust, body rates, torques and rotor speeds
against time, each with its limits as dashed lines."""

from __future__ import annotations

import numpy as np

from gcs.model import get_params
from gcs.model.rotors import thrust_limits, torque_limits
from gcs.ui.colors import AXIS_COLORS, LIMIT


def _series(label, color, dash=False, width=1.5):
    s = {"label": label, "stroke": color, "width": width}
    if dash:
        s["dash"] = (6.0, 4.0)
    return s


def chart_specs(t: np.ndarray, states, params="crazyflie2", max_body_rate: float | None = None) -> list[dict]:
    """The four charts as (title, data, series) dicts; limits are constant series."""
    p = get_params(params)
    ones = np.ones_like(t)
    t_min, t_max = thrust_limits(p)
    tau_lim = torque_limits(p)
    time_series = {"label": "t [s]"}
    specs = [
        {
            "title": "Thrust [N]",
            "data": (t, states.thrust, t_max * ones, t_min * ones),
            "series": (time_series, _series("T", AXIS_COLORS[2], width=2), _series("T max", LIMIT, True), _series("T min", LIMIT, True)),
        },
        {
            "title": "Body rates [rad/s]",
            "data": (t, *states.omega.T),
            "series": (time_series, *(_series(f"w{a}", c) for a, c in zip("xyz", AXIS_COLORS))),
        },
        {
            "title": "Torques [mN m]",
            "data": (t, *(states.torque.T * 1e3), tau_lim[0] * 1e3 * ones, -tau_lim[0] * 1e3 * ones),
            "series": (time_series, *(_series(f"tau {a}", c) for a, c in zip("xyz", AXIS_COLORS)),
                       _series("roll/pitch limit", LIMIT, True), _series("-limit", LIMIT, True)),
        },
        {
            "title": "Rotor speeds [rad/s]",
            "data": (t, *states.rotor_speed.T, p.omega_max * ones),
            "series": (time_series, *(_series(f"rotor {i + 1}", c) for i, c in enumerate(AXIS_COLORS)), _series("limit", LIMIT, True)),
        },
    ]
    if max_body_rate is not None:
        rates = specs[1]
        rates["data"] = (*rates["data"], max_body_rate * ones)
        rates["series"] = (*rates["series"], _series("limit", LIMIT, True))
    return specs


def decimate(t: np.ndarray, max_points: int = 1500) -> np.ndarray:
    """Indices of at most max_points samples (the page need not draw every one)."""
    step = max(1, int(np.ceil(t.size / max_points)))
    idx = np.arange(0, t.size, step)
    return idx if idx[-1] == t.size - 1 else np.append(idx, t.size - 1)
