"""The ground's camera motion capture flying a lock-step SITL vehicle (sensor set
mocap-cameras: the SITL makes no position measurement; ATT_POS_MOCAP from gcs.mocap
through the fleet is its only aiding), and the SITL's --anchors option."""

import subprocess

import pytest

from gcs.bench.estimation import fly_row
from gcs.errors import InputError
from gcs.sitl import anchors_arg, sitl_binary


def test_mocap_cameras_fly_the_hover_and_the_flight_is_deterministic():
    a = fly_row("hover", "mocap-cameras")
    assert a["final_mode"] == "idle"
    assert a["estimate_rmse_m"] < 0.01, a
    m = a["mocap"]["vehicle"]
    assert m["sent"] > 500 and m["position_rmse_m"] < 0.005
    b = fly_row("hover", "mocap-cameras")
    assert a["estimate_rmse_m"] == b["estimate_rmse_m"]  # lock-step: the same frames


def _run(*args):
    return subprocess.run([str(sitl_binary()), "--free-run", "0.05", *args], capture_output=True, text=True,
                          timeout=30)


def test_sitl_anchors_option():
    ok = _run("--sensors", "uwb-toa", "--anchors", "0,0,3;1,0,3;0,1,3;1,1,0", "--sensor", "anchor-dead=4@0")
    assert ok.returncode == 0, ok.stderr
    bad = _run("--sensors", "uwb-toa", "--anchors", "0,0,3;1,0")
    assert bad.returncode == 2 and "--anchors: anchor 2" in bad.stderr
    nine = ";".join(["0,0,3"] * 9)
    assert "more than 8" in _run("--anchors", nine).stderr
    # the options name anchors of the given list, not of Table 6.1
    few = _run("--sensors", "uwb-toa", "--anchors", "0,0,3;1,0,3;0,1,3", "--sensor", "anchor-dead=5@0")
    assert few.returncode == 2 and "anchor 1..3" in few.stderr
    with pytest.raises(InputError, match="1..8 anchors"):
        anchors_arg([(0, 0, 0)] * 9)
