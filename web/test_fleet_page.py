"""A fleet mission in a real browser (issue 14): `gcs serve --mission missions/fleet3.json`,
Plan: the page receives each vehicle's route in its own colour and a ghost per vehicle,
the conflicts are listed and marked, and the Fleet time slider moves every ghost to
where its own trajectory is at that time. Asserted on the scene messages the page
received (viser's worker hands them to the page; a hook records those under
/fleet_plan), not on pixels."""

import re
import shutil

import pytest

from browser_helpers import gui_field, new_context, screenshot

from gcs.sitl import REPO
from gcs.ui.fleet_plan_view import vehicle_color

pytestmark = pytest.mark.browser

SMALL = {"width": 800, "height": 560}  # software WebGL: a small canvas
PAGE_WAIT_MS = 180_000  # bounds that only decide a failure on a busy machine

RECORDER = r"""
(() => {
  window.__fleetPlan = {routes: {}, ghosts: {}, marks: 0};
  const Real = window.Worker;
  window.Worker = function (...args) {
    const w = new Real(...args);
    w.addEventListener('message', (ev) => {
      const msgs = (ev.data && ev.data.messages) || [];
      for (const m of msgs) {
        const name = m && m.name;
        if (typeof name !== 'string' || !name.startsWith('/fleet_plan/')) continue;
        let r;
        if ((r = name.match(/^\/fleet_plan\/([^/]+)\/route$/)) && m.props && m.props.colors) {
          window.__fleetPlan.routes[r[1]] = Array.from(m.props.colors.slice(0, 3));
        } else if ((r = name.match(/^\/fleet_plan\/([^/]+)\/ghost$/)) && m.position) {
          window.__fleetPlan.ghosts[r[1]] = Array.from(m.position);
        } else if (/^\/fleet_plan\/marks\/[0-9]+$/.test(name)) {
          window.__fleetPlan.marks += 1;
        }
      }
    });
    return w;
  };
  window.Worker.prototype = Real.prototype;
})();
"""


def _readout(page, t: float) -> dict:
    """The server's readout of the ghosts at t: vehicle id -> (x, y, z)."""
    el = page.get_by_text(re.compile(rf"^t = {t:.2f} s · ")).first
    el.wait_for(timeout=PAGE_WAIT_MS)
    return {vid: tuple(float(c) for c in xyz) for vid, *xyz in
            re.findall(r"(\w+) \(([-0-9.]+), ([-0-9.]+), ([-0-9.]+)\)", el.inner_text())}


def _ghosts_at(page, where: dict) -> None:
    """Waits until the page's last ghost positions are `where` (to the readout's 5 mm)."""
    page.wait_for_function(
        "(w) => Object.entries(w).every(([v, p]) => { const g = window.__fleetPlan.ghosts[v];"
        " return g && g.every((c, i) => Math.abs(c - p[i]) < 0.006); })", arg=where, timeout=PAGE_WAIT_MS)


def test_fleet_plan_routes_conflicts_and_the_slider_moving_every_ghost(serve, browser, tmp_path):
    missions = tmp_path / "missions"
    missions.mkdir()
    shutil.copy(REPO / "missions" / "fleet3.json", missions / "fleet3.json")
    url = serve("--mission", str(missions / "fleet3.json"), "--missions-dir", str(missions),
                "--logs", str(tmp_path / "logs"), "--vehicles", "0")
    ctx = new_context(browser, SMALL)
    page = ctx.new_page()
    page.add_init_script(RECORDER)
    try:
        page.goto(url)
        page.get_by_text("Connected").first.wait_for(timeout=PAGE_WAIT_MS)
        page.get_by_text("30 jobs, 2 obstacles").first.wait_for(timeout=PAGE_WAIT_MS)
        page.get_by_role("tab", name="Plan").click(timeout=PAGE_WAIT_MS)
        page.get_by_role("button", name="Plan").click(timeout=PAGE_WAIT_MS)
        page.get_by_text(re.compile(r"Fleet plan accepted")).first.wait_for(timeout=PAGE_WAIT_MS)
        page.get_by_text(re.compile(r"conflicts? before deconfliction")).first.wait_for(timeout=PAGE_WAIT_MS)

        # each vehicle's route in its own colour (the fleet's order: cf1, cf2, cf3)
        ids = ["cf1", "cf2", "cf3"]
        page.wait_for_function("(ids) => ids.every(v => window.__fleetPlan.routes[v])", arg=ids, timeout=PAGE_WAIT_MS)
        routes = page.evaluate("() => window.__fleetPlan.routes")
        assert [tuple(routes[v]) for v in ids] == [vehicle_color(k) for k in range(3)]
        assert page.evaluate("() => window.__fleetPlan.marks") >= 1  # the closest approach (and any conflicts)
        page.get_by_text(re.compile(r"Closest as flown \(orange\): cf\d-cf\d s [0-9.]+ at")).first.wait_for(timeout=PAGE_WAIT_MS)

        # the slider moves every ghost to its own trajectory's point at that time
        start = _readout(page, 0.0)
        _ghosts_at(page, start)
        gui_field(page, "Fleet time [s]").fill("20")
        page.keyboard.press("Enter")
        later = _readout(page, 20.0)
        assert sorted(later) == ids and all(later[v] != start[v] for v in ids)
        _ghosts_at(page, later)
        screenshot(page, "fleet-plan")
    finally:
        ctx.close()
