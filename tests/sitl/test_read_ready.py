"""gcs.sitl._read_ready: a child that does not say READY in time is killed and named,
with what it wrote on stderr; the caller is never left waiting on a live child's
stderr (seen: a starved machine, the page's consumer still importing after 60 s, and
gcs bench fleet waiting forever)."""

import subprocess
import sys
import time

import pytest

from gcs.sitl import _read_ready


def test_a_child_too_slow_to_say_ready_is_killed_and_named():
    proc = subprocess.Popen([sys.executable, "-c", "import sys, time; print('busy', file=sys.stderr, flush=True); "
                             "time.sleep(60)"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    t0 = time.monotonic()
    with pytest.raises(RuntimeError, match=r"slow thing did not start within 1 s: busy"):
        _read_ready(proc, "slow thing", timeout=1.0)
    assert time.monotonic() - t0 < 30 and proc.poll() is not None


def test_ready_fields_are_read():
    proc = subprocess.Popen([sys.executable, "-c", "print('READY a=1 b=x', flush=True)"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    fields = _read_ready(proc, "quick thing", timeout=30.0)
    assert fields["a"] == "1" and fields["b"] == "x"
    proc.wait(10)
