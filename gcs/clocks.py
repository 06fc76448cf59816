"""The ground clock, one protocol for both kinds of simulation and for real vehicles:

    now_us()        the ground's time in microseconds
    wait(seconds)   let that much of it pass
    barrier(ids)    make sure every frame the vehicles sent in answer to what the
                    ground sent so far has arrived (lock-step: a zero-length grant;
                    wall clock: nothing to do, replies come when they come)
    lockstep        True when the ground decides every instant

`WallClock` is CLOCK_MONOTONIC. `LockstepClock` is the time master of a lock-step
co-simulation: it grants simulated time to every vehicle with a SIM_CLOCK frame sent
through the vehicle's own link (gcs.fleet.Vehicle.send_clock), so the grant follows
every frame the ground sent before it, and it waits for each vehicle's SIM_CLOCK
answer, which follows every frame the vehicle produced up to the granted instant
(firmware/sitl/sitl_main.c run_lockstep, sitl_input.c). The ground's time is the simulated time
since the vehicles' boot. After each grant the fleet writes what the vehicles sent
during it to the flight log, vehicle by vehicle, stamped with the granted instant:
two runs with the same seed give the same log.
"""

from __future__ import annotations

import threading
import time
from typing import Protocol

# Simulated time per grant when waiting: the ground acts (heartbeats, polls) at least
# this often. 20 ms is the heartbeat granularity the fleet needs (it sends every 200 ms).
GRANT_STEP_US = 20_000
TICK_US = 1000  # the SITL steps whole milliseconds


class Clock(Protocol):
    """The ground clock's protocol (the module docstring): WallClock, LockstepClock."""

    lockstep: bool

    def now_us(self) -> int: ...

    def wait(self, seconds: float) -> None: ...

    def barrier(self, ids=None) -> None: ...


class WallClock:
    """The ground clock for wall-clock vehicles: CLOCK_MONOTONIC in microseconds."""

    lockstep = False

    def now_us(self) -> int:
        return time.monotonic_ns() // 1000

    def wait(self, seconds: float) -> None:
        time.sleep(seconds)

    def barrier(self, ids=None) -> None:
        return None


class LockstepClock:
    """The time master of lock-step vehicles (see the module docstring).

    `fleet` is a gcs.fleet.Fleet whose vehicles `ids` are reachable; `before_step(t_us)`,
    if given, runs before every grant of `wait` (the fleet's heartbeats). A vehicle that
    does not answer a grant within `timeout` wall seconds is an error (a dead process),
    never a reason to move on."""

    lockstep = True

    def __init__(self, fleet, ids, before_step=None, timeout: float = 120.0):
        self.fleet = fleet
        self.ids = list(ids)
        self.before_step = before_step
        self.timeout = timeout
        self.t_us = 0
        self.wall_s = 0.0
        self.cut: set[int] = set()  # vehicles whose simulated link is cut
        self._acked: dict[int, int] = {vid: -1 for vid in self.ids}
        self._cv = threading.Condition()
        fleet.attach_clock(self)
        self._grant(0, self.ids, log=False)  # after it, every frame sent before time 0 is in
        fleet.restart_log()  # what came before time 0 depends on start-up order

    def now_us(self) -> int:
        return self.t_us

    def on_answer(self, vid: int, t_us: int) -> None:
        """Called by the fleet's receive path for each SIM_CLOCK answer, in order after
        the frames that came before it."""
        with self._cv:
            if t_us > self._acked.get(vid, -1):
                self._acked[vid] = t_us
            self._cv.notify_all()

    def _grant(self, t_us: int, ids, log: bool = True) -> None:
        w0 = time.perf_counter()
        target = (t_us // TICK_US) * TICK_US
        with self._cv:
            for vid in ids:
                self._acked[vid] = -1
        for vid in ids:
            self.fleet.vehicle(vid).send_clock(target, cut=vid in self.cut)
        deadline = time.monotonic() + self.timeout
        with self._cv:
            while True:
                late = [vid for vid in ids if self._acked.get(vid, -1) < target]
                if not late:
                    break
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"lock-step: vehicles {late} did not reach t = {target} us "
                                       f"within {self.timeout:.0f} s")
                self._cv.wait(left)
        self.t_us = max(self.t_us, target)
        if log:
            self.fleet.write_pending_log(ids, self.t_us)
        self.wall_s += time.perf_counter() - w0

    def advance_to(self, t_us: int) -> None:
        if t_us // TICK_US * TICK_US > self.t_us:
            self._grant(int(t_us), self.ids)

    def barrier(self, ids=None) -> None:
        """A grant of the present instant: answered at once, after every frame the
        vehicles sent in answer to what came before it."""
        self._grant(self.t_us, self.ids if ids is None else list(ids))

    def wait(self, seconds: float) -> None:
        """Advance simulated time by `seconds` (whole ticks, rounded up), in grants of
        at most GRANT_STEP_US, with the before_step hook before each."""
        end = self.t_us + -(-int(seconds * 1e6) // TICK_US) * TICK_US
        while self.t_us < end:
            if self.before_step:
                self.before_step(self.t_us)
            self.advance_to(min(end, self.t_us + GRANT_STEP_US))

    def set_cut(self, vid: int, cut: bool = True) -> None:
        """Cuts (or restores) the simulated link of one vehicle from the next grant on:
        its bridge drops every other frame both ways, as a radio out of range would."""
        (self.cut.add if cut else self.cut.discard)(vid)

    def close(self) -> None:
        self.fleet.attach_clock(None)
