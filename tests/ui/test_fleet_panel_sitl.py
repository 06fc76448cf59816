"""The Fleet tab with a real SITL vehicle (wall clock, as `gcs serve` runs it) started
just above the low-battery threshold: it takes off, the core lands it for low battery
(its STATUSTEXT WARNING "low battery: ..."), and the panel says so in the row and in a
notification. No browser: the panel on a real viser server."""


import numpy as np
import pytest

from gcs.facts import BATTERY_LOW_FRACTION

from tests.ui.waits import until

from gcs.sitl import Simulation

pytestmark = pytest.mark.timeout(400)
LOW_FRACTION = BATTERY_LOW_FRACTION  # FC_CORE_LOW_BATTERY_V on the battery's line (facts.toml [battery])
WAIT_S = 180.0  # bounds that only decide a failure (a busy machine)


def _until(cond, what: str, timeout: float = WAIT_S):
    until(cond, what, timeout, 0.05)


def test_a_low_battery_landing_shows_in_the_fleet_tab():
    import viser

    from gcs.fleet import Fleet
    from gcs.flight_prep import arm_and_take_off
    from gcs.ui.fleet_panel import FleetPanel

    sim = Simulation(1, lockstep=False, overrides={"battery_fraction": LOW_FRACTION + 0.004})
    fleet = Fleet(sim.ground_session())
    fleet.own_session = True
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    panel = None
    try:
        sim.start()
        fleet.start_heartbeats(0.25)
        panel = FleetPanel(server, fleet, None, dict(zip(sim.ids, sim.homes)), sim.clock)
        _until(lambda: 1 in panel.rows and panel.rows[1].battery is not None, "the vehicle's row with its battery")
        row = panel.rows[1]
        assert "low battery" not in row.status.content
        arm_and_take_off({1: fleet.vehicle(1)}, {1: 0.5}, sim.clock)
        row.flown = True  # what the panel's Start sets (here the test flies the vehicle itself)
        _until(lambda: "(low battery)" in row.status.content, "the row says it lands for low battery")
        assert any(t == "Vehicle 1: low battery" for t, _ in panel.notices)
        _until(lambda: "Vehicle 1: landed (low battery)" in row.status.content, "landed, for low battery")
        volts, percent = row.battery
        assert volts < 3.07 and percent <= 6 and f"{volts:.2f} V" in row.status.content
        assert np.isfinite(volts)
    finally:
        if panel is not None:
            panel.close()
        fleet.close()
        sim.stop()
        server.stop()
