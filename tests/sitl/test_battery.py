"""The SITL's battery and the core's low-battery landing (issue 14, "Endurance"), over
the real link (lock-step SITL, bridge, Zenoh), started part-charged with the SITL's
--battery-fraction (as `--param battery_fraction=F`, the ground's overrides):

- a hover drains the battery so that a full charge lasts 6-7 minutes (measured from
  two SYS_STATUS voltages of the same 5 Hz status stream, 30 s of hover apart), and a
  manoeuvring flight drains it faster than the hover;
- a hover that reaches the low-battery threshold lands where it is by itself, says
  so once (STATUSTEXT WARNING "low battery: ...") and goes hover -> landing -> idle;
- ARM and TAKEOFF are refused (COMMAND_ACK DENIED and a STATUSTEXT) while low.

Every instant is a lock-step grant: the figures do not depend on the machine's load.
The thresholds come from firmware/include/fc_core.h (FC_CORE_LOW_BATTERY_V) and
firmware/sitl/sitl_battery.c (3.0 V empty, 4.2 V full, linear). Parameter set:
crazyflie2."""

import numpy as np
import pytest

from gcs.facts import BATTERY_EMPTY_V, BATTERY_FULL_V, BATTERY_LOW_FRACTION, BATTERY_LOW_V

from gcs.fleet import Fleet
from gcs.flight_prep import arm_and_take_off, wait_until
from gcs.link import dialect
from gcs.link import upload as up
from gcs.sitl import Simulation
from gcs.trajectory import hermite_piece

pytestmark = pytest.mark.timeout(300)
D = dialect.load()

EMPTY_MV, FULL_MV = 1e3 * BATTERY_EMPTY_V, 1e3 * BATTERY_FULL_V  # linear in the charge
LOW_V = BATTERY_LOW_V                   # FC_CORE_LOW_BATTERY_V
LOW_FRACTION = BATTERY_LOW_FRACTION     # 5 %
STATUS_PERIOD_US = 200_000              # SYS_STATUS at 5 Hz, on vehicle ticks k * 200 ms
HOVER_HEIGHT_M = 1.0


def started(fraction: float, seed: int):
    sim = Simulation(1, lockstep=True, seed=seed, overrides={"battery_fraction": fraction})
    fleet = Fleet(listen=[sim.endpoint], seed=seed)
    try:
        sim.start()
        sim.attach(fleet, before_step=lambda t: fleet.heartbeat([1]))
    except BaseException:
        fleet.close()
        sim.stop()
        raise
    return sim, fleet


@pytest.fixture
def flight(request):
    sim, fleet = started(request.param, seed=31)
    try:
        yield sim, fleet.vehicle(1)
    finally:
        fleet.close()
        sim.stop()


def wait_to_status_instant(clock) -> None:
    """On to the next multiple of the status period: the last SYS_STATUS then was sent
    at exactly clock.now_us() (the lock-step clock is the vehicle's simulated time)."""
    left = -clock.now_us() % STATUS_PERIOD_US
    clock.wait(left * 1e-6 if left else STATUS_PERIOD_US * 1e-6)


def status_now(v, clock):
    """(t_us, SYS_STATUS) of the status frame sent at this very instant."""
    with v.subscribe({"SYS_STATUS"}) as q:
        wait_to_status_instant(clock)
        got = q.answers(0.0)
    assert got, "no SYS_STATUS"
    return clock.now_us(), got[-1]


def drain_mv_per_s(v, clock, seconds: float) -> float:
    t1, s1 = status_now(v, clock)
    clock.wait(seconds)
    t2, s2 = status_now(v, clock)
    return (s1.voltage_battery - s2.voltage_battery) / ((t2 - t1) * 1e-6)


def hops(n: int, span_m: float, piece_s: float) -> list:
    """n rest-to-rest pieces back and forth along x at the hover height."""
    out = []
    for i in range(n):
        a, b = np.zeros((4, 4)), np.zeros((4, 4))
        a[0, :3] = (span_m * (i % 2), 0.0, HOVER_HEIGHT_M)
        b[0, :3] = (span_m * ((i + 1) % 2), 0.0, HOVER_HEIGHT_M)
        out.append(up.Piece(up.POLY7, piece_s, hermite_piece(a, b, piece_s).reshape(32)))
    return out


def texts(q) -> list:
    out = []
    while (m := q.get_nowait()) is not None:
        out.append((m.severity, m.text))
    return out


@pytest.mark.parametrize("flight", [1.0], indirect=True)
def test_hover_endurance_is_6_to_7_minutes_and_manoeuvres_drain_faster(flight):
    sim, v = flight
    clock = sim.clock
    v.upload(hops(16, 0.8, 1.0))
    arm_and_take_off({1: v}, {1: HOVER_HEIGHT_M}, clock)
    clock.wait(2.0)  # settled
    hover = drain_mv_per_s(v, clock, 30.0)
    endurance_s = (FULL_MV - EMPTY_MV) / hover
    print(f"hover drain {hover:.3f} mV/s: full to empty in {endurance_s:.1f} s "
          f"({endurance_s / 60:.2f} min), to the low-battery landing in "
          f"{endurance_s * (1 - LOW_FRACTION):.1f} s")
    assert 360.0 <= endurance_s <= 420.0
    assert endurance_s * (1 - LOW_FRACTION) >= 360.0  # the missions' default endurance_s fits
    offset, _ = v.timesync(clock, samples=1)
    assert v.start_trajectory(clock.now_us() + offset + 500_000) == D.MAV_RESULT_ACCEPTED
    clock.wait(1.0)
    assert v.mode == "follow"
    manoeuvre = drain_mv_per_s(v, clock, 14.0)  # inside the 16 s of hops
    print(f"manoeuvre drain {manoeuvre:.3f} mV/s ({manoeuvre / hover:.2f} x hover)")
    assert v.mode == "follow"
    assert manoeuvre > 1.05 * hover


@pytest.mark.parametrize("flight", [LOW_FRACTION + 8.0 / 400.0], indirect=True)  # ~8 s of hover left
def test_low_battery_hover_lands_where_it_is_and_says_so_once(flight):
    sim, v = flight
    clock = sim.clock
    with v.subscribe({"STATUSTEXT"}) as q:
        arm_and_take_off({1: v}, {1: HOVER_HEIGHT_M}, clock)
        assert not any(t.startswith("low battery") for _, t in texts(q))
        x0, y0, _ = v.truth["pos"]  # ENU, as it hovers
        assert wait_until(clock, lambda: v.mode == "landing", 30.0)
        assert wait_until(clock, lambda: v.mode == "idle", 15.0)
        clock.wait(1.0)
        seen = texts(q)
    low = [(sev, t) for sev, t in seen if t.startswith("low battery")]
    assert len(low) == 1, seen
    assert low[0][0] == D.MAV_SEVERITY_WARNING
    assert low[0][1].startswith("low battery: landing"), low
    modes = [m["mode"] for m in sim.sitls[0].modes()]
    assert modes[-3:] == ["hover", "landing", "idle"], modes
    assert v.custom["landed"]  # the HEARTBEAT's landed flag, a second after idle
    x, y, z = v.truth["pos"]
    assert abs(x - x0) < 0.05 and abs(y - y0) < 0.05  # where it was
    assert abs(z) < 0.05  # on the floor (home z = 0)
    with v.subscribe({"STATUSTEXT"}) as q:
        assert v.arm() == D.MAV_RESULT_DENIED
        clock.wait(0.05)
        assert any(t.startswith("low battery") for _, t in texts(q))


@pytest.mark.parametrize("flight", [0.03], indirect=True)
def test_arm_and_takeoff_are_refused_while_low(flight):
    sim, v = flight
    clock = sim.clock
    with v.subscribe({"STATUSTEXT"}) as q:
        _, status = status_now(v, clock)
        clock.wait(0.05)
        seen = texts(q)
    assert status.battery_remaining == 3
    assert abs(status.voltage_battery - (EMPTY_MV + 0.03 * (FULL_MV - EMPTY_MV))) <= 1
    assert not status.onboard_control_sensors_health & D.MAV_SYS_STATUS_SENSOR_BATTERY
    assert not status.onboard_control_sensors_health & D.MAV_SYS_STATUS_PREARM_CHECK
    with v.subscribe({"STATUSTEXT"}) as q:
        assert v.arm() == D.MAV_RESULT_DENIED
        assert v.takeoff(1.0) == D.MAV_RESULT_DENIED
        clock.wait(0.5)
        seen += texts(q)
    assert any(t == "low battery: arming refused" for _, t in seen), seen
    assert any(t == "low battery: takeoff refused" for _, t in seen), seen
    assert any(sev == D.MAV_SEVERITY_WARNING and t.startswith("low battery: arming refused (")
               for sev, t in seen), seen  # the latch's own report, once
    assert v.mode == "idle"
    assert sim.sitls[0].proc.poll() is None


def test_battery_fraction_out_of_range_is_refused():
    with pytest.raises(RuntimeError, match="battery-fraction"):
        started(1.5, seed=32)
