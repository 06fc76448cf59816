"""The planner reports its stages (the web UI's progress bar): increasing fractions in
[0, 1), one per min-snap leg, the same plan as without a callback."""

import numpy as np

from gcs import mission
from gcs.planning.plan import plan_mission


def test_progress_is_reported_per_stage_and_changes_nothing():
    m = mission.load("missions/two_tables.json")
    seen = []
    with_cb = plan_mission(m, progress=lambda f, stage: seen.append((f, stage)))
    without = plan_mission(m)
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and 0 < fractions[0] and fractions[-1] < 1
    assert sum("minimum-snap leg" in s for _, s in seen) >= 2
    np.testing.assert_array_equal(with_cb.trajectory.coeffs, without.trajectory.coeffs)
