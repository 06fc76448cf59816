"""The vehicle refuses what it cannot fly and says why, over the real link (lock-step
SITL, bridge, Zenoh): the reproducers of issue 10. A HOLD piece at x = 3e38 is refused
at upload (outside the flight volume) and the trajectory already there stays and
starts; a trajectory outside a configured `--volume` is refused; a piece that is fine
at time scale 1 is refused by START at scale 16. Each refusal is a STATUSTEXT naming
the rule and the piece. Parameter set: crazyflie2."""

import numpy as np
import pytest

from gcs.fleet import Fleet
from gcs.flight_prep import arm_and_take_off
from gcs.link import dialect
from gcs.link import upload as up
from gcs.sitl import Simulation
from gcs.trajectory import hermite_piece

pytestmark = pytest.mark.timeout(120)
D = dialect.load()


def poly7(p0, p1, duration):
    a, b = np.zeros((4, 4)), np.zeros((4, 4))
    a[0, :3], b[0, :3] = p0, p1
    return up.Piece(up.POLY7, duration, hermite_piece(a, b, duration).reshape(32))


def hold(point, duration):
    c = np.zeros((4, 8))
    c[:3, 0] = point
    return up.Piece(up.HOLD, duration, c.reshape(32))


@pytest.fixture
def vehicle(request):
    volume = getattr(request, "param", None)
    sim = Simulation(1, lockstep=True, seed=12, volume=volume)
    fleet = Fleet(listen=[sim.endpoint], seed=12)
    try:
        sim.start()
        sim.attach(fleet, before_step=lambda t: fleet.heartbeat([1]))
        yield sim, fleet.vehicle(1)
    finally:
        fleet.close()
        sim.stop()


def texts_during(v, action):
    with v.subscribe({"STATUSTEXT"}) as q:
        out = action()
        seen = []
        m = q.next(0.01)
        while m is not None:
            seen.append(m.text)
            m = q.get_nowait()
    return out, seen


def test_hold_at_3e38_is_refused_and_the_previous_trajectory_stays(vehicle):
    sim, v = vehicle
    good = [poly7((0, 0, 1), (0.5, 0, 1), 2.0)]
    v.upload(good)
    err, seen = texts_during(v, lambda: pytest.raises(up.UploadError, v.upload, [hold((3e38, 0, 1), 2.0)]))
    assert "INVALID" in str(err.value)
    assert any("upload refused: volume p0" in t for t in seen), seen
    assert [p.packed() for p in v.download(1)] == [p.packed() for p in good]
    arm_and_take_off({1: v}, {1: 1.0}, sim.clock)
    offset, _ = v.timesync(sim.clock, samples=1)
    assert v.start_trajectory(sim.clock.now_us() + offset + 10**6) == D.MAV_RESULT_ACCEPTED  # the kept one


@pytest.mark.parametrize("vehicle", [((-1.0, -1.0, 0.0), (1.0, 1.0, 2.0))], indirect=True)
def test_a_trajectory_outside_the_configured_volume_is_refused(vehicle):
    sim, v = vehicle
    v.upload([poly7((0, 0, 1), (0.9, 0, 1), 2.0)])  # inside the 2 m box
    _, seen = texts_during(v, lambda: pytest.raises(up.UploadError, v.upload, [poly7((0, 0, 1), (1.5, 0, 1), 2.0)]))
    assert any("upload refused: volume p0" in t for t in seen), seen


def test_start_at_scale_16_is_refused_when_scale_1_is_fine(vehicle):
    sim, v = vehicle
    r = v.upload([poly7((0, 0, 1), (1, 0, 1), 2.0)])
    arm_and_take_off({1: v}, {1: 1.0}, sim.clock)
    t0 = sim.clock.now_us() + 3 * 10**6  # ground clock = vehicle clock minus its offset
    offset, _ = v.timesync(sim.clock, samples=1)
    result, seen = texts_during(v, lambda: v.start_trajectory(t0 + offset, 16.0, r.upload_id))
    assert result == D.MAV_RESULT_DENIED
    assert any("start refused: acceleration p0" in t and "x16" in t for t in seen), seen
    assert v.start_trajectory(t0 + offset, 1.0, r.upload_id) == D.MAV_RESULT_ACCEPTED


def test_no_takeoff_on_the_imu_alone():
    """mocap-cameras with no motion-capture bridge on the ground: the estimate has no
    aiding at all, so the vehicle refuses to leave the floor (and says why) rather than
    take off on dead reckoning."""
    sim = Simulation(1, lockstep=True, seed=13, sensors="mocap-cameras")
    fleet = Fleet(listen=[sim.endpoint], seed=13)
    try:
        sim.start()
        sim.attach(fleet, before_step=lambda t: fleet.heartbeat([1]))
        v = fleet.vehicle(1)
        assert v.arm() == D.MAV_RESULT_ACCEPTED
        sim.clock.wait(1.0)
        r, seen = texts_during(v, lambda: v.takeoff(1.0))
        assert r == D.MAV_RESULT_TEMPORARILY_REJECTED
        assert any("no live position aiding" in t for t in seen), seen
        assert v.disarm() == D.MAV_RESULT_ACCEPTED
        with pytest.raises(RuntimeError, match="no live position aiding"):
            arm_and_take_off({1: v}, {1: 1.0}, sim.clock)  # asks again for 5 s, then gives up
        assert v.custom.get("landed") and v.truth["pos"][2] < 0.01
    finally:
        fleet.close()
        sim.stop()


def test_the_ground_asks_the_capacity_and_refuses_more_pieces_before_sending(vehicle):
    """The capacity is the vehicle's answer (PARAM TRAJ_CAPACITY), never assumed: our
    SITL tells its trajectory memory's size, and one piece more is refused on the ground
    naming the vehicle, the pieces and the capacity, with nothing uploaded."""
    from gcs import facts
    from gcs.errors import InputError
    from gcs.flight_prep import check_capacity

    sim, v = vehicle
    cap = up.query_capacity(v)
    assert cap == facts.TRAJ_CAPACITY
    pieces = [hold((0.0, 0.0, 1.0), 0.5) for _ in range(cap)]
    assert check_capacity(v, pieces, "vehicle 1") == cap
    with v.subscribe({"TRAJECTORY_PIECE_REQUEST", "TRAJECTORY_UPLOAD_ACK"}) as q:
        with pytest.raises(InputError, match=rf"vehicle 1: {cap + 1} pieces, the vehicle's trajectory memory holds {cap}"):
            check_capacity(v, pieces + pieces[:1], "vehicle 1")
        assert q.next(0.05) is None  # no upload started
