"""Lock-step flights are a function of their seed: `gcs fly --lockstep --seed S` twice
gives the same flight log byte for byte (every MAVLink frame both ways, in the same
order, stamped with simulated time), for 1 and 3 vehicles, perfect sensors and UWB
TOA, with and without 30 % frame loss, and also while busy processes hog both cores.
Real SITL processes, bridges and Zenoh (gcs.flight). Parameter set: crazyflie2."""

import numpy as np
import pytest

from gcs.bench.sync import busy_processes
from gcs.flight import fly
from gcs.logs.tlog import iter_records
from gcs.trajectory import Trajectory, hermite_piece

pytestmark = pytest.mark.timeout(300)


def hop(duration=1.5):
    """Rest to rest 0.5 m along x at 0.5 m height, and back (1.5 s each way)."""
    here = np.zeros((4, 4))
    here[0] = [0.0, 0.0, 0.5, 0.0]
    there = here.copy()
    there[0, 0] = 0.5
    pieces = [hermite_piece(here, there, duration), hermite_piece(there, here, duration)]
    return Trajectory([duration, duration], np.array(pieces))


def first_difference(a, b) -> str:
    ra, rb = list(iter_records(a)), list(iter_records(b))
    for i, (x, y) in enumerate(zip(ra, rb)):
        if (x.t_us, x.frame) != (y.t_us, y.frame):
            return f"record {i}: t {x.t_us} vs {y.t_us}, frame {x.frame.hex()} vs {y.frame.hex()}"
    return f"{len(ra)} vs {len(rb)} records"


def flown(tmp_path, name, **kw):
    return fly(hop(), lockstep=True, seed=3, log=str(tmp_path / f"{name}.tlog"), **kw)


@pytest.mark.parametrize("vehicles", [1, 3])
@pytest.mark.parametrize("sensors", ["perfect", "uwb-toa"])
@pytest.mark.parametrize("loss", [0.0, 0.3])
def test_same_seed_same_flight_log(tmp_path, vehicles, sensors, loss):
    a = flown(tmp_path, "a", vehicles=vehicles, sensors=sensors, loss=loss)
    b = flown(tmp_path, "b", vehicles=vehicles, sensors=sensors, loss=loss)
    assert a["log_sha256"] == b["log_sha256"], first_difference(a["log"], b["log"])
    for v in a["vehicles"].values():
        assert v["final_mode"] == "idle" and v["home_error_m"] < 0.15, v
        assert v["failsafe_events"] == 0
    if loss:  # the loss was real, and the same in both runs
        assert a["vehicles"]["1"]["link"]["lost"] == b["vehicles"]["1"]["link"]["lost"] > 0
        assert a["vehicles"]["1"]["upload_frames_sent"] > a["vehicles"]["1"]["upload_pieces"] + 1


def test_the_seed_matters(tmp_path):
    """The digest is not constant: another seed draws other sensor noise and clocks."""
    a = flown(tmp_path, "a", sensors="uwb-toa")
    b = fly(hop(), lockstep=True, seed=4, sensors="uwb-toa", log=str(tmp_path / "b.tlog"))
    assert a["log_sha256"] != b["log_sha256"]


def test_same_flight_log_while_both_cores_are_busy(tmp_path):
    quiet = flown(tmp_path, "quiet", vehicles=3, sensors="uwb-toa", loss=0.3)
    with busy_processes(2):  # both cores
        busy = [flown(tmp_path, f"busy{i}", vehicles=3, sensors="uwb-toa", loss=0.3) for i in range(2)]
    for r in busy:
        assert r["log_sha256"] == quiet["log_sha256"], first_difference(quiet["log"], r["log"])


def test_what_came_before_time_zero_is_not_in_the_log(tmp_path):
    """A vehicle's boot HEARTBEAT reaches the ground before the lock-step clock attaches
    or not, as the processes happen to start: the log begins at simulated time 0
    whichever way it went (a frame logged before the clock is forgotten)."""
    from gcs.fleet import Fleet
    from gcs.logs.tlog import TlogWriter
    from gcs.sitl import Simulation

    tlog = TlogWriter(tmp_path / "boot.tlog")
    sim = Simulation(2, sensors="perfect", lockstep=True, seed=3)
    session = sim.ground_session()
    fleet = Fleet(session, tlog=tlog, seed=3)
    try:
        sim.start()
        fleet.wait_for(sim.ids, timeout=30.0)
        tlog.write(b"\xfd\x09early-boot-frame", 123)  # as if a boot HEARTBEAT had come in time
        clock = sim.attach(fleet)
        assert tlog.frames == 0
        clock.wait(0.1)
    finally:
        fleet.close()
        sim.stop()
        session.close()
    tlog.close()
    records = list(iter_records(tmp_path / "boot.tlog"))
    assert records and all(r.t_us > 0 for r in records)  # stamped with granted instants only
    assert all(b"early-boot-frame" not in r.frame for r in records)
