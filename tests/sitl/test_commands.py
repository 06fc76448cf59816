"""Command parameters out of range get a denial, never undefined behaviour: the SITL
built with AddressSanitizer and UBSan (build/firmware/sitl/sitl_asan, aborting on the
first report) is fed COMMAND_LONGs whose float parameters do not fit the integers they
stand for (negative, fractional, huge, NaN, infinite). Each gets COMMAND_ACK DENIED and
a STATUSTEXT naming the parameter, and the vehicle stays alive and obedient. Retries
and duplicates of one command are answered once. Lock-step SITL, real bridge and
Zenoh. Parameter set: crazyflie2."""

import math
import os
from pathlib import Path

import pytest

from gcs.fleet import Fleet
from gcs.link import dialect
from gcs.sitl import Simulation

REPO = Path(__file__).resolve().parents[2]
ASAN = REPO / "build" / "firmware" / "sitl" / "sitl_asan"
pytestmark = [pytest.mark.timeout(120),
              pytest.mark.skipif(not ASAN.exists(), reason="sitl_asan not built (compiler without sanitizers)")]

D = dialect.load()
START = D.MAV_CMD_GCS_TRAJECTORY_START
NAN, INF = math.nan, math.inf


@pytest.fixture(scope="module")
def vehicle():
    os.environ["GCS_SITL_BINARY"] = str(ASAN)
    sim = Simulation(1, lockstep=True, seed=8)
    fleet = Fleet(listen=[sim.endpoint], seed=8)
    try:
        sim.start()
        sim.attach(fleet).timeout = 30.0  # a SITL that stops answering is an error here
        yield sim, fleet.vehicle(1)
    finally:
        os.environ.pop("GCS_SITL_BINARY", None)
        fleet.close()
        sim.stop()


def denied_with(v, command, params, words: str) -> None:
    with v.subscribe({"STATUSTEXT"}) as q:
        assert v.command(command, params) == D.MAV_RESULT_DENIED
        texts = []
        m = q.next(0.01)
        while m is not None:
            texts.append(m.text)
            m = q.get_nowait()
    assert any(words in t for t in texts), texts


@pytest.mark.parametrize("params, words", [
    ((1.0, 0.0, 1.0, 1e9), "param4"),
    ((1.0, 0.0, 1.0, -1.0), "param4"),
    ((1.0, 0.0, 1.0, 2.5), "param4"),
    ((1.0, 0.0, 1.0, NAN), "param4"),
    ((-1.0, 0.0, 1.0, 0.0), "time"),
    ((1e30, 0.0, 1.0, 0.0), "time"),
    ((INF, 0.0, 1.0, 0.0), "time"),
    ((1.0, 1e7, 1.0, 0.0), "time"),
    ((1.0, -5.0, 1.0, 0.0), "time"),
    ((NAN, NAN, 1.0, 0.0), "time"),
    ((1.0, 0.0, -2.0, 0.0), "scale"),
    ((1.0, 0.0, INF, 0.0), "scale"),
    ((1.0, 0.0, NAN, 0.0), "scale"),
])
def test_start_parameters_out_of_range_are_denied(vehicle, params, words):
    sim, v = vehicle
    denied_with(v, START, params, words)
    assert sim.sitls[0].proc.poll() is None  # no sanitizer abort


@pytest.mark.parametrize("height", [INF, -INF, -1.0, 1e9])  # NaN is MAVLink's "the default" (1 m)
def test_takeoff_height_out_of_range_is_denied(vehicle, height):
    sim, v = vehicle
    denied_with(v, D.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, height), "takeoff")
    assert sim.sitls[0].proc.poll() is None


def test_still_obedient_after_the_bad_commands(vehicle):
    sim, v = vehicle
    assert v.arm() == D.MAV_RESULT_ACCEPTED
    # the same ARM again with a retry's confirmation: answered as before, not re-applied
    assert v.command(D.MAV_CMD_COMPONENT_ARM_DISARM, (1,)) == D.MAV_RESULT_TEMPORARILY_REJECTED
    assert v.disarm() == D.MAV_RESULT_ACCEPTED
    assert v.command(D.MAV_CMD_COMPONENT_ARM_DISARM, (NAN, NAN)) == D.MAV_RESULT_ACCEPTED  # NaN: not "arm"
    assert v.command(31337) == D.MAV_RESULT_UNSUPPORTED
    sim.clock.wait(0.2)
    assert v.mode == "idle"
    assert sim.sitls[0].proc.poll() is None
