"""MAVLink 2 signing with a fleet key: `gcs keys new` writes it with mode 0600; a SITL
started with the key obeys signed commands and uploads, and rejects unsigned ones,
ones signed with another key, and replays of signed frames. Parameter set: crazyflie2."""

import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs.fleet import Fleet
from gcs.link import dialect, signing
from gcs.link.upload import POLY7, Piece, UploadError
from gcs.sitl import Simulation

REPO = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.timeout(60)


def test_keys_new_mode_0600(tmp_path):
    p = tmp_path / "k" / "fleet.key"
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "keys", "new", str(p)], capture_output=True,
                       text=True, cwd=REPO)
    assert r.returncode == 0, r.stderr
    assert stat.S_IMODE(p.stat().st_mode) == 0o600
    assert len(signing.read_key(p)) == 32
    r = subprocess.run([sys.executable, "-m", "gcs.cli", "keys", "new", str(p)], capture_output=True,
                       text=True, cwd=REPO)
    assert r.returncode == 2 and "exists" in r.stderr
    os.chmod(p, 0o644)
    with pytest.raises(Exception, match="readable"):
        signing.read_key(p)


def test_signed_vehicle_rejects_unsigned_wrong_key_and_replay(tmp_path):
    key_file = tmp_path / "fleet.key"
    signing.new_key(key_file)
    other = tmp_path / "other.key"
    signing.new_key(other)
    sim = Simulation(1, lockstep=True, key_file=str(key_file), seed=9)
    good = Fleet(listen=[sim.endpoint], key=signing.read_key(key_file))
    try:
        sim.start()
        sim.attach(good, timeout=20)
        v = good.vehicle(1)
        d = dialect.load()
        # signed: works
        pieces = [Piece(POLY7, 1.0, np.r_[np.zeros(16), 1.0, np.zeros(15)])]
        assert v.upload(pieces).pieces == 1
        # unsigned and wrongly signed: no answer at all
        for key in (None, signing.read_key(other)):
            v2 = good.vehicle(1)
            mav = dialect.new_mavlink()
            if key is not None:
                signing.setup(mav, key)
            saved = v2.mav
            v2.mav = mav
            try:
                with pytest.raises(TimeoutError):
                    v2.command(d.MAV_CMD_COMPONENT_ARM_DISARM, (1,), timeout=0.1, retries=2)
                with pytest.raises(UploadError):
                    v2.upload(pieces, retry_timeout=0.02, max_retries=3)
            finally:
                v2.mav = saved
        # replay: a captured signed arm command sent again is ignored
        msg = v.mav.command_long_encode(1, 1, d.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        frame = bytes(msg.pack(v.mav))
        v.mav.seq = (v.mav.seq + 1) % 256
        with v.subscribe({"COMMAND_ACK"}) as q:
            v.pub.put(frame)
            first = q.get(1.0)
            assert first is not None and first.result == d.MAV_RESULT_ACCEPTED
            assert v.disarm() == d.MAV_RESULT_ACCEPTED
            while q.get(0.05) is not None:
                pass
            v.pub.put(frame)  # the same bytes again
            assert q.get(0.3) is None
        # the vehicle stays disarmed
        sim.clock.wait(0.6)
        assert v.mode == "idle"
    finally:
        good.close()
        sim.stop()
