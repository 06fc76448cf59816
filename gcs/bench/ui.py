"""`gcs bench ui`: how often each vehicle's pose reaches the browser page.

Starts `gcs serve` with N SITL vehicles and opens the page in headless Debian
Chromium (Playwright). Viser decodes its websocket in a web worker, so the page's
Worker is wrapped before the page loads and every pose update for
/fleet/vehicle-<id>/estimate that the worker hands to the page is counted: this is
what the page actually received, after the server, the websocket and the decoder."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

NAME = "ui"
HELP = "pose updates per second per vehicle reaching the web page, 3 SITL vehicles (target >= 30 Hz)"

COUNTER = r"""
(() => {
  window.__gcsPoses = {};
  window.__gcsLast = {};
  const Real = window.Worker;
  window.Worker = function (...args) {
    const w = new Real(...args);
    w.addEventListener('message', (ev) => {
      let s;
      try { s = JSON.stringify(ev.data); } catch (e) { return; }
      if (!s) return;
      // count a pose only when it differs from the vehicle's last one: a message the
      // worker hands over twice is not a second update
      const re = /"name":"\/fleet\/vehicle-([0-9]+)\/estimate","position":(\[[^\]]*\])/g;
      let m;
      while ((m = re.exec(s)) !== null) {
        if (window.__gcsLast[m[1]] !== m[2]) window.__gcsPoses[m[1]] = (window.__gcsPoses[m[1]] || 0) + 1;
        window.__gcsLast[m[1]] = m[2];
      }
    });
    return w;
  };
  window.Worker.prototype = Real.prototype;
})();
"""


from gcs.ui.telemetry_feed import TELEMETRY_HZ  # noqa: E402  (light: numpy and the dialect only)


def add_arguments(p) -> None:
    p.add_argument("--vehicles", type=int, default=3)
    p.add_argument("--seconds", type=float, default=20.0, help="counting window")
    p.add_argument("--sensors", default="mocap")


def run(args) -> dict:
    from playwright.sync_api import sync_playwright

    from gcs.headless_chromium import CHROMIUM, VIEWPORT, launch
    from gcs.link.transport import free_port

    if not os.path.exists(CHROMIUM):
        raise RuntimeError(f"{CHROMIUM} is needed (apt-get install chromium)")
    port = free_port()
    serve = subprocess.Popen([sys.executable, "-m", "gcs.cli", "serve", "--port", str(port), "--vehicles", str(args.vehicles),
                              "--sensors", args.sensors, "--logs", tempfile.mkdtemp(prefix="gcs-bench-logs-")],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with sync_playwright() as pw:
            browser = launch(pw)
            page = browser.new_page(viewport=VIEWPORT)
            page.add_init_script(COUNTER)
            deadline = time.monotonic() + 60
            while True:
                try:
                    page.goto(f"http://127.0.0.1:{port}")
                    break
                except Exception:
                    if time.monotonic() > deadline:
                        raise
                    time.sleep(0.5)
            page.get_by_text("Connected").first.wait_for(timeout=60_000)
            page.wait_for_function(f"() => Object.keys(window.__gcsPoses).length >= {args.vehicles}", timeout=60_000)
            time.sleep(8.0)  # past the first seconds, when the page still drains a backlog
            c0, t0 = page.evaluate("() => ({...window.__gcsPoses})"), time.monotonic()
            time.sleep(args.seconds)
            c1, t1 = page.evaluate("() => ({...window.__gcsPoses})"), time.monotonic()
            browser.close()
    finally:
        serve.terminate()
        try:
            serve.wait(15)
        except subprocess.TimeoutExpired:
            serve.kill()
    rates = {f"vehicle-{k}": round((c1.get(k, 0) - c0.get(k, 0)) / (t1 - t0), 1) for k in sorted(c1, key=int)}
    return {
        "vehicles": args.vehicles,
        "sensors": args.sensors,
        "params": "crazyflie2",
        "window_s": round(t1 - t0, 2),
        "pose_updates_hz": rates,
        "min_hz": min(rates.values()) if rates else 0.0,
        "target_hz": 30.0,
        "server_push_hz": TELEMETRY_HZ,
        "measured_at": "in the page, as the viser worker delivers messages (headless Chromium, software WebGL)",
    }
