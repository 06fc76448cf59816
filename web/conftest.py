"""Browser fixtures: a `gcs serve` process on a free loopback port and a headless
Debian Chromium driven by Playwright (never a downloaded browser). Without
/usr/bin/chromium the browser tests are skipped, except when GCS_REQUIRE_BROWSER=1
(CI), where they fail."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import pytest

from gcs.headless_chromium import CHROMIUM, VIEWPORT, launch
from gcs.link.transport import free_port

from browser_helpers import new_context

@pytest.fixture(scope="session")
def browser():
    if not os.path.exists(CHROMIUM):
        if os.environ.get("GCS_REQUIRE_BROWSER") == "1":
            pytest.fail(f"{CHROMIUM} is missing and browser tests are mandatory here (apt-get install chromium)")
        pytest.skip(f"{CHROMIUM} not installed")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = launch(pw)
        yield b
        b.close()


def start_server(args: list[str], port: int, timeout: float = 60.0) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-m", "gcs.cli", "serve", "--port", str(port), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"gcs serve exited: {proc.stdout.read()}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                return proc
        except OSError:
            time.sleep(0.2)
    proc.kill()
    raise RuntimeError("gcs serve did not start listening")


@pytest.fixture
def serve():
    procs = []

    def _start(*args: str) -> str:
        port = free_port()
        procs.append(start_server(list(args), port))
        return f"http://127.0.0.1:{port}"

    yield _start
    for p in procs:
        p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()


@pytest.fixture
def page(browser):
    ctx = new_context(browser, VIEWPORT)
    pg = ctx.new_page()
    yield pg
    ctx.close()
