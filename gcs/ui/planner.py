"""Adapter from the mission planner (gcs.planning) to the Plan tab."""
from __future__ import annotations


def plan_mission(mission, progress=None):
    from gcs.ui.plan_panel import PlanOutcome  # noqa: F401
    from gcs.errors import InputError

    raise InputError("planning pipeline not wired yet")
