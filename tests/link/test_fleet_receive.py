"""The ground's receive path (gcs.fleet.Vehicle._receive) decodes only the frames it acts
on or a subscription asks for, and keeps the latest ODOMETRY/POSITION_TARGET frames
undecoded until read: what the fleet knows, counts, logs and hands to subscriptions
is what pymavlink's parser of every frame (Vehicle._parse, the signed links' path)
gives, for a real SITL's datagrams (through its real bridge and Zenoh), including a
frame with a broken checksum and a datagram with stray bytes."""

import time

import numpy as np
import pytest

from gcs.fleet import Fleet
from gcs.logs.tlog import TlogWriter, iter_records
from gcs.sitl import Simulation

pytestmark = pytest.mark.timeout(120)


def _datagrams(seconds=2.0):
    sim = Simulation(1, lockstep=False, seed=11)
    got = []
    session = sim.ground_session()
    try:
        sub = session.declare_subscriber("fleet/1/mav/up", lambda s: got.append(s.payload.to_bytes()))
        sim.start()
        deadline = time.monotonic() + 30
        while len(got) < 5 and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(seconds)
        sub.undeclare()
    finally:
        session.close()
        sim.stop()
    return list(got)


def _damaged(datagrams):
    """A copy with one frame's checksum broken (in the 4th datagram's last frame: a
    frame the ground does not decode, or one it does) and stray bytes before the 6th."""
    out = list(datagrams)
    d = bytearray(out[3])
    d[-1] ^= 0xFF
    out[3] = bytes(d)
    d = bytearray(out[4])
    d[12] ^= 0x55  # the first frame's payload (the ODOMETRY estimate leads each tick)
    out[4] = bytes(d)
    out[5] = b"\x00\x01" + out[5]
    return out


def _state_equal(a, b):
    if a is None or b is None:
        return a is b
    return a.keys() == b.keys() and all(np.array_equal(np.asarray(a[k]), np.asarray(b[k]), equal_nan=True)
                                        for k in a)


def test_the_receive_path_knows_what_the_parser_of_every_frame_knows(tmp_path):
    datagrams = _damaged(_datagrams())
    assert len(datagrams) > 50
    fleets, subs, vehicles = {}, {}, {}
    for name, vid in (("fast", 91), ("parser", 92)):  # ids nothing publishes on: fed by hand
        fleets[name] = Fleet(tlog=TlogWriter(tmp_path / f"{name}.tlog"))
        vehicles[name] = fleets[name].vehicle(vid)
        subs[name] = vehicles[name].subscribe({"ATTITUDE_QUATERNION", "STATUSTEXT"}).__enter__()
    try:
        for i, data in enumerate(datagrams):
            vehicles["fast"]._receive(data, float(i))
            with vehicles["parser"].lock:
                vehicles["parser"]._parse(data, float(i))
            a, b = vehicles["fast"], vehicles["parser"]
            assert _state_equal(a.estimate, b.estimate) and _state_equal(a.truth, b.truth)
            assert _state_equal(a.setpoint, b.setpoint)
        a, b = vehicles["fast"], vehicles["parser"]
        for k in ("frames_rx", "bytes_rx", "lost", "bad", "mode", "custom", "heartbeat_t"):
            assert getattr(a, k) == getattr(b, k), k
        assert a.bad >= 2 and a.estimate is not None and a.mode is not None  # 2 checksums, the stray bytes
        assert list(a._rx_times) == list(b._rx_times)
        got = {n: [bytes(m.get_msgbuf()) for m in subs[n]._drain_all()] for n in subs}
        assert got["fast"] == got["parser"] and len(got["fast"]) > 10
    finally:
        for f in fleets.values():
            f.tlog.close()
            f.close()
    frames = {n: [r.frame for r in iter_records(tmp_path / f"{n}.tlog")] for n in fleets}
    assert frames["fast"] == frames["parser"] and len(frames["fast"]) == a.frames_rx
