"""The Replay tab's reading of a flight log (no browser)."""

import numpy as np
import pytest

from gcs.errors import InputError
from gcs.logs import tlog
from gcs.ui.replay_data import load_replay, sample, tracking_error
from tests.logs.test_mcap import make_log, truth


def test_replay_reads_poses_setpoints_and_modes(tmp_path):
    path = tmp_path / "f.tlog"
    make_log(path, tlog.load_dialect(), n=50)
    vehicles, duration = load_replay(path)
    assert list(vehicles) == [1]
    v = vehicles[1]
    assert duration == pytest.approx(1.0, abs=1e-3)
    assert v.est[0].size == v.tru[0].size == 50
    # truth in ENU as sent, estimate offset by (0.01, -0.02, 0.03)
    t_k = v.tru[0][10]
    np.testing.assert_allclose(v.tru[1][10], truth(0.2)[0], atol=1e-5)
    np.testing.assert_allclose(v.est[1][10] - v.tru[1][10], [0.01, -0.02, 0.03], atol=1e-5)
    pos, q, var = sample(v.est, t_k + 1e-4)
    np.testing.assert_allclose(var, [0.09, 0.04, 0.01], atol=1e-6)  # ENU order of the NED variances
    t, err = tracking_error(v)
    # the setpoint is held from its last record (written just after each estimate)
    expected = [np.linalg.norm(truth(0.02 * k)[0] + [0.01, -0.02, 0.03] - truth(0.02 * (k - 1))[0] - [0.1, 0, 0])
                for k in range(1, 50)]
    np.testing.assert_allclose(err[1:], expected, atol=1e-5)
    assert np.isnan(err[0])
    assert v.mode_at(duration) == "idle" and v.mode_at(0.0) == "unknown"  # custom_mode 0
    assert sample(v.est, -1.0) is None


def test_replay_refuses_a_log_without_poses(tmp_path):
    path = tmp_path / "empty.tlog"
    with tlog.TlogWriter(path) as w:
        gnd = tlog.load_dialect().MAVLink(None, srcSystem=255, srcComponent=190)
        w.write(gnd.heartbeat_encode(6, 8, 0, 0, 4).pack(gnd), 1_000_000)
    with pytest.raises(InputError, match="no vehicle poses"):
        load_replay(path)
    with pytest.raises(InputError, match="cannot read"):
        load_replay(tmp_path / "missing.tlog")
