"""Helpers for the browser tests (imported by name; conftest.py holds the fixtures)."""

from __future__ import annotations

from pathlib import Path

ARTIFACTS = Path(__file__).resolve().parent / "artifacts"


SCREENSHOT_TIMEOUT_MS = 180_000


def screenshot(page, name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / f"{name}.png"
    # software WebGL on a busy machine can take tens of seconds for one frame: the
    # screenshot waits for it (a slow machine, not a failure)
    page.screenshot(path=str(path), timeout=SCREENSHOT_TIMEOUT_MS)
    return path


ACTION_TIMEOUT_MS = 120_000  # bounds that only decide a failure


def new_context(browser, viewport):
    """A browser context whose clicks and fills wait up to ACTION_TIMEOUT_MS for the
    page (Playwright's default is 30 s: software WebGL on a busy machine once took
    longer than that to take a click on a tab)."""
    ctx = browser.new_context(viewport=viewport)
    ctx.set_default_timeout(ACTION_TIMEOUT_MS)
    return ctx


def gui_field(page, label: str):
    """The input of a viser GUI field by its exact label text: the input in the same
    row as the label (viser's <label for=...> does not point at the input)."""
    import re

    label_el = page.locator("label").filter(has_text=re.compile(f"^{re.escape(label)}$")).first
    return label_el.locator("xpath=ancestor::div[contains(@class, 'mantine-Flex-root')][1]").locator("input:not([type=hidden])").first


FLIGHT_TIMEOUT_MS = 120_000  # a flight of the SITL on a busy machine: bounds that only decide a failure


def upload_start_until_landed(page, logs_dir, name: str, vehicle: int = 1, while_flying=None) -> Path:
    """The Fleet tab's flight of one vehicle (the tab open, the vehicle listed): Upload,
    see it uploaded, Start, see it flying (then while_flying(), if given), then landed
    (screenshots `name`-flying and `name`-landed); returns the one flight log written
    in `logs_dir`."""
    page.get_by_role("button", name="Upload").first.click()
    page.get_by_text("trajectory uploaded").first.wait_for(timeout=60_000)
    page.get_by_role("button", name="Start").first.click()
    page.get_by_text(f"Vehicle {vehicle}: flying").first.wait_for(timeout=FLIGHT_TIMEOUT_MS)
    if while_flying is not None:
        while_flying()
    screenshot(page, f"{name}-flying")
    page.get_by_text(f"Vehicle {vehicle}: landed").first.wait_for(timeout=FLIGHT_TIMEOUT_MS)
    screenshot(page, f"{name}-landed")
    logs = list(Path(logs_dir).glob("*.tlog"))
    assert len(logs) == 1 and logs[0].stat().st_size > 10_000, logs
    return logs[0]
