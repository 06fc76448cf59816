"""Waiting in the UI tests: a condition polled until it holds; the bound only decides
a failure (a busy machine), never an outcome."""

import time

import pytest


def until(cond, what: str, timeout: float, poll_s: float = 0.02) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            pytest.fail(f"not within {timeout:g} s: {what}")
        time.sleep(poll_s)
