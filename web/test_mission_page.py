"""The operator's path in a real browser: open the page, add three jobs by clicking
the canvas, add an obstacle, press Plan, see the summary; a bad mission file gives an
error naming the field and the current mission stays."""

import json
import re
import shutil

import pytest

from browser_helpers import gui_field, new_context, screenshot, upload_start_until_landed

from gcs.headless_chromium import VIEWPORT

pytestmark = pytest.mark.browser

# the canvas centre shows the room centre (initial camera looks at it); these offsets
# stay well inside the 4 m x 4 m demo room and away from its jobs
CLICKS = [(0, -40), (70, 10), (-70, 20)]


def _jobs_in_table(page) -> list[str]:
    return page.locator("table.gcs-jobs tr td:first-child").all_inner_texts()


def _serve_demo(serve, tmp_path, *extra):
    missions = tmp_path / "missions"
    missions.mkdir()
    shutil.copy("missions/demo.json", missions / "demo.json")
    return missions, serve("--mission", str(missions / "demo.json"), "--missions-dir", str(missions),
                           "--logs", str(tmp_path / "logs"), *extra)


def test_click_jobs_add_obstacle_plan_upload_fly(serve, page, tmp_path):
    missions, url = _serve_demo(serve, tmp_path, "--vehicles", "1")
    page.goto(url)
    page.get_by_text("Connected").first.wait_for(timeout=180_000)  # viser's client on a busy machine
    page.get_by_text("4 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    canvas = page.locator("canvas").first
    box = canvas.bounding_box()
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    for n, (dx, dy) in enumerate(CLICKS, start=1):
        page.mouse.click(cx + dx, cy + dy)
        page.get_by_text(f"{4 + n} jobs, 0 obstacles").first.wait_for(timeout=60_000)
    assert _jobs_in_table(page)[-3:] == ["J1", "J2", "J3"]
    page.get_by_role("button", name="Add obstacle").click()
    page.get_by_text("7 jobs, 1 obstacles").first.wait_for(timeout=60_000)
    page.get_by_text("Obstacle O1").first.wait_for(timeout=60_000)
    screenshot(page, "mission-edited")

    page.get_by_role("tab", name="Plan").click()
    page.get_by_role("button", name="Plan").click()
    summary = page.get_by_text(re.compile(r"Planned 7 jobs")).first
    summary.wait_for(timeout=120_000)
    text = summary.inner_text()
    assert "Duration" in text and "pieces" in text and "feasible" in text and "minsnap" in text
    for title in ("Thrust [N]", "Rotor speeds [rad/s]"):
        page.get_by_text(title).first.wait_for(timeout=60_000)
    screenshot(page, "mission-planned")

    # the order shows in the job table
    page.get_by_role("tab", name="Mission").click()
    orders = page.locator("table.gcs-jobs tr td:last-child").all_inner_texts()
    assert sorted(int(o) for o in orders if o) == list(range(1, 8))

    # fly it: upload to the vehicle, start, flying, then landed
    page.get_by_role("tab", name="Fleet").click()
    page.get_by_text(re.compile(r"Vehicle 1: (idle|unknown)")).first.wait_for(timeout=60_000)
    # in flight, the position-error axis scales to its data: centimetres, not uPlot's 0..100 of zeros
    logs = [upload_start_until_landed(page, tmp_path / "logs", "fleet",
                                      while_flying=lambda: page.wait_for_function(ERROR_AXIS_FITS, timeout=60_000))]

    # replay the flight just recorded: open, scrub, play at 10x, pause
    page.get_by_role("tab", name="Replay").click()
    gui_field(page, "Log file").fill(logs[0].name)
    page.keyboard.press("Enter")
    page.get_by_role("button", name="Open").click()
    summary = page.get_by_text(re.compile(r"1 vehicle, [0-9.]+ s of log")).first
    summary.wait_for(timeout=60_000)
    log_s = float(re.search(r"([0-9.]+) s of log", summary.inner_text()).group(1))
    page.get_by_text(re.compile(r"t = 0\.00 s · vehicle 1")).first.wait_for(timeout=60_000)
    # the middle of the recorded follow phase (from the log itself: a busy machine
    # stretches the hover and landing phases, not this)
    assert 0.0 < following_middle_s(logs[0]) < log_s
    gui_field(page, "Replay time [s]").fill(f"{following_middle_s(logs[0]):.1f}")
    page.keyboard.press("Enter")
    page.get_by_text(re.compile(r"t = [0-9.]+ s · vehicle 1: flying")).first.wait_for(timeout=60_000)
    screenshot(page, "replay-scrubbed")
    gui_field(page, "Speed").click()
    page.get_by_role("option", name="10x").click()
    page.get_by_role("button", name="Play").click()
    page.get_by_text(re.compile(r"t = [0-9.]+ s · vehicle 1: landed")).first.wait_for(timeout=60_000)
    page.get_by_role("button", name="Pause").click()


# viser's uPlot testpoint: the Fleet tab's error chart has flown data (> 0) under a
# y axis whose top holds the data and is at most 1 m
ERROR_AXIS_FITS = """() => Object.values((window.__viserTestpoints || {}).uplots || {}).some(({chart}) => {
  if (!chart.series.some(s => s.label === 'vehicle 1')) return false;
  const peak = Math.max(...Array.from(chart.data[1] || [0]));
  return peak > 0 && chart.scales.y.max >= peak && chart.scales.y.max <= 1.0;
})"""


def following_middle_s(log) -> float:
    """Seconds from the log's first record to the middle of vehicle 1's follow mode
    (its HEARTBEATs)."""
    from gcs.link import dialect
    from gcs.logs.tlog import decode

    t0, follow = None, []
    for rec, m in decode(log):
        t0 = rec.t_us if t0 is None else t0
        if m is not None and m.get_type() == "HEARTBEAT" and m.get_srcSystem() == 1 \
                and dialect.decode_custom_mode(m.custom_mode)["mode"] == "follow":
            follow.append(rec.t_us)
    assert follow, "no follow mode in the log"
    return ((follow[0] + follow[-1]) / 2 - t0) / 1e6


def test_save_and_a_broken_file(serve, page, tmp_path):
    missions, url = _serve_demo(serve, tmp_path, "--vehicles", "0")
    page.goto(url)
    page.get_by_text("Connected").first.wait_for(timeout=180_000)  # viser's client on a busy machine
    page.get_by_text("4 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    canvas = page.locator("canvas").first.bounding_box()
    spot = (canvas["x"] + canvas["width"] / 2 + 70, canvas["y"] + canvas["height"] / 2 + 10)
    page.mouse.click(*spot)
    page.get_by_text("5 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    # select it (a click where a job stands selects it) and edit its fields
    page.mouse.click(*spot)
    page.get_by_text("Job J1").first.wait_for(timeout=60_000)
    for label, value in (("Priority", "2"), ("Dwell [s]", "1.5"), ("Height [m]", "1.4")):
        gui_field(page, label).fill(value)
        page.keyboard.press("Enter")
    row = page.locator("table.gcs-jobs tr").filter(has_text="J1").first
    page.wait_for_function("() => [...document.querySelectorAll('table.gcs-jobs tr')].some("
                           "r => r.innerText.includes('J1') && r.innerText.includes('1.40') && r.innerText.includes('1.5'))",
                           timeout=60_000)
    assert "\t2\t" in row.inner_text() or " 2 " in row.inner_text().replace("\t", " ")
    page.get_by_role("button", name="Add obstacle").click()
    page.get_by_text("5 jobs, 1 obstacles").first.wait_for(timeout=60_000)
    # save, then a file that does not load: the error names the field, nothing lost
    gui_field(page, "File").fill("mission.json")
    page.keyboard.press("Enter")
    page.get_by_role("button", name="Save").click()
    page.get_by_text("Saved").first.wait_for(timeout=60_000)
    saved = json.loads((missions / "mission.json").read_text())
    assert len(saved["jobs"]) == 5 and len(saved["obstacles"]) == 1
    # Save under the name of another mission: the page asks first; Cancel keeps it
    demo_before = (missions / "demo.json").read_text()
    gui_field(page, "File").fill("demo.json")
    page.keyboard.press("Enter")
    page.get_by_role("button", name="Save").click()
    page.get_by_text("Replace demo.json?").first.wait_for(timeout=60_000)
    page.get_by_role("button", name="Cancel").click()
    page.get_by_text("Replace demo.json?").first.wait_for(state="hidden", timeout=60_000)
    assert (missions / "demo.json").read_text() == demo_before
    page.get_by_role("button", name="Save").click()
    page.get_by_role("button", name="Replace").click()
    page.get_by_text(re.compile(r"\(demo\.json\): 5 jobs, 1 obstacles")).first.wait_for(timeout=60_000)
    assert len(json.loads((missions / "demo.json").read_text())["jobs"]) == 5
    bad = json.loads((missions / "demo.json").read_text())
    bad["jobs"][1]["position"] = [1, 2]
    (missions / "broken.json").write_text(json.dumps(bad))
    page.reload()
    page.get_by_text("Connected").first.wait_for(timeout=180_000)  # viser's client on a busy machine
    page.get_by_text("5 jobs, 1 obstacles").first.wait_for(timeout=60_000)  # the server kept the mission
    gui_field(page, "File").fill("broken.json")
    page.keyboard.press("Enter")
    page.get_by_role("button", name="Load").click()
    page.get_by_text(re.compile(r"jobs\[1\]\.position: expected 3 numbers")).first.wait_for(timeout=60_000)
    assert page.get_by_text("5 jobs, 1 obstacles").first.is_visible()
    # Undo takes back the last edit
    page.get_by_role("button", name="Undo").click()
    page.get_by_text("5 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    screenshot(page, "mission-load-error")


def test_two_tabs_see_the_same_mission(serve, browser, tmp_path):
    """Every tab edits the one mission on the server: a job added in one appears in
    the other, and so does an undo."""
    _, url = _serve_demo(serve, tmp_path, "--vehicles", "0")
    ctx = new_context(browser, VIEWPORT)
    first, second = ctx.new_page(), ctx.new_page()
    for p in (first, second):
        p.goto(url)
        p.get_by_text("Connected").first.wait_for(timeout=180_000)
        p.get_by_text("4 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    box = first.locator("canvas").first.bounding_box()
    first.mouse.click(box["x"] + box["width"] / 2 - 70, box["y"] + box["height"] / 2 + 20)
    second.get_by_text("5 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    assert "J1" in second.locator("table.gcs-jobs tr td:first-child").all_inner_texts()
    second.get_by_role("button", name="Undo").click()
    first.get_by_text("4 jobs, 0 obstacles").first.wait_for(timeout=60_000)
    ctx.close()
