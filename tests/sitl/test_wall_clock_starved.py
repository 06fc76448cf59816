"""A wall-clock SITL that the scheduler starves keeps flying (issue 10, "wall-clock mode
keeps flying while the machine is busy").

The starvation is made, not hoped for: the SITL process is stopped (SIGSTOP) for
STOP_S while it hovers on UWB, then continued. The SITL must run the ticks it missed
back to back, each with its physics and sensor samples, so the core never sees its
time jump with no measurements (a jump over FC_CORE_AID_LOST_LAND_US, 1 s, was an
aiding-lost landing of a healthy vehicle: a loaded `make test` saw it). STOP_S stays
below the link-loss timeout (3 s): the ground's heartbeats wait in the socket
meanwhile and are read during the catch-up.

What is asserted does not depend on how long the stop really lasted, only that it
lasted at least STOP_S (a busy machine only makes it longer; beyond the SITL's catch-up
bound of 5 s the test is skipped, since then a skip is the defined behaviour). The
vehicle lands only when told, and an aiding-lost landing says so (STATUSTEXT, console).
Parameter set: crazyflie2."""

import os
import signal
import time

import pytest

from gcs.fleet import Fleet
from gcs.flight_prep import arm_and_take_off, wait_until
from gcs.sitl import Simulation

pytestmark = pytest.mark.timeout(120)
STOP_S = 1.6          # over FC_CORE_AID_LOST_LAND_US (1 s), under the link-loss 3 s
CATCH_UP_BOUND_S = 4.5  # below the SITL's WALL_CLOCK_CATCH_UP_NS (5 s), with margin


def test_a_starved_wall_clock_vehicle_keeps_hovering():
    sim = Simulation(1, lockstep=False, sensors="uwb-toa", seed=12)
    fleet = Fleet(listen=[sim.endpoint], seed=12)
    try:
        sim.start()
        clock = sim.attach(fleet)
        fleet.start_heartbeats(0.1, [1])
        v = fleet.vehicle(1)
        arm_and_take_off({1: v}, {1: 1.0}, clock)
        clock.wait(1.0)  # settle in hover
        pid = sim.sitls[0].proc.pid
        t0 = time.monotonic()
        os.kill(pid, signal.SIGSTOP)
        try:
            time.sleep(STOP_S)  # the starvation itself; no outcome is read from it
        finally:
            os.kill(pid, signal.SIGCONT)
        stopped_s = time.monotonic() - t0
        if stopped_s > CATCH_UP_BOUND_S:
            pytest.skip(f"the stop lasted {stopped_s:.1f} s, beyond the SITL's catch-up bound")
        clock.wait(2.0)  # time to catch up and fly on
        console = sim.sitls[0].console.snapshot()
        modes = [m["mode"] for m in sim.sitls[0].modes()]
        assert not any(line.startswith(("AIDING_LOST", "CLOCK_SKIP")) for line in console), console
        assert "landing" not in modes, modes
        assert v.mode == "hover"
        assert v.land() == 0  # MAV_RESULT_ACCEPTED
        assert wait_until(clock, lambda: v.mode == "idle", 15.0), v.mode
    finally:
        fleet.close()
        sim.stop()
