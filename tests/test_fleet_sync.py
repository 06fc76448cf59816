"""Three SITL vehicles started in sync by the fleet (TIMESYNC offsets and "start at
T"), each with its own random clock offset the fleet never sees. In wall-clock mode
the skew (on CLOCK_MONOTONIC: every SITL prints the instant of its boot and reports,
in a STATUSTEXT, the start it accepted) is a benchmark figure (`gcs bench sync`);
here only behaviour is asserted. In lock-step the offsets are found exactly.
Vehicle parameter set: crazyflie2."""

import numpy as np
import pytest

from gcs.bench.sync import estimate_rates_hz
from gcs.flight import fly
from gcs.trajectory import Trajectory

pytestmark = pytest.mark.timeout(90)


def hover_line(duration=1.5):
    c = np.zeros((1, 4, 8))
    c[0, 2, 0] = 0.5
    return Trajectory([duration], c)


def test_three_wall_clock_vehicles_start_together_and_land():
    """Behaviour only: the skew and telemetry rate are wall-clock figures, measured by
    `gcs bench sync` (with and without busy processes), not asserted here."""
    r = fly(hover_line(), vehicles=3, lockstep=False, seed=4)
    assert r["start_skew_clock"] == "CLOCK_MONOTONIC"
    offsets = [v["clock_offset_us"] for v in r["vehicles"].values()]
    assert len(set(offsets)) == 3  # different clocks: the sync had something to do
    assert max(offsets) - min(offsets) > 1000
    for vid, v in r["vehicles"].items():
        assert v["final_mode"] == "idle"
        assert v["home_error_m"] < 0.05
        assert v["failsafe_events"] == 0


def test_three_vehicles_lockstep_offsets_exact(tmp_path):
    log = tmp_path / "sync.tlog"
    r = fly(hover_line(), vehicles=3, lockstep=True, seed=5, log=str(log))
    for v in r["vehicles"].values():
        assert abs(v["clock_offset_us"] - v["true_clock_offset_us"]) <= 1
        assert v["home"][0] in (0.0, 1.0, 2.0)
    assert r["start_skew_ms"] <= 0.001
    # `gcs bench sync`'s telemetry rate counts the estimate stream only (ODOMETRY of
    # component 1, sent at 50 Hz): in simulated time it is 50 Hz, while all the frames
    # a vehicle sends (truth, setpoints, heartbeats, ...) come several times as often
    rates = estimate_rates_hz(log, [1, 2, 3])
    assert all(abs(hz - 50.0) < 1.0 for hz in rates.values()), rates
