"""The ahead-of-time kernel extensions (gcs.kernels, built by `python -m gcs.aot`)
compute what the numba JIT kernels compute, and stale ones are not used."""

import numpy as np
import pytest

from gcs import kernels
from gcs.examples import figure_eight


def _aot(group):
    try:
        mod = __import__(f"gcs.{kernels.module_name(group)}", fromlist=["x"])
    except ImportError:
        pytest.skip(f"{kernels.module_name(group)} not built (python -m gcs.aot)")
    if mod.source_hash() != kernels.source_hash(group):
        pytest.skip(f"{kernels.module_name(group)} is stale")
    return mod


def test_tsp_kernels_agree():
    aot, jit = _aot("tsp"), kernels.jit("tsp")
    rng = np.random.default_rng(4)
    p = rng.uniform(0, 100, (60, 2))
    c = np.ascontiguousarray(np.sqrt(((p[:, None] - p[None]) ** 2).sum(-1)))
    cls = np.r_[0, rng.integers(1, 4, 59)].astype(np.int64)
    args = (c, cls, 300, 7, 12, 5, 59, 1 << 30, 0.05, 0.02, 100, 1.0, 0.5)
    ta, ca = aot.ils(*args)
    tj, cj = jit.ils(*args)
    assert np.array_equal(ta, tj) and ca == cj
    assert aot.tour_cost(ta, c) == pytest.approx(ca)
    small = np.ascontiguousarray(c[:9, :9])
    ha, hj = aot.held_karp(small, cls[:9], True), jit.held_karp(small, cls[:9], True)
    assert np.array_equal(ha[0], hj[0]) and ha[1] == hj[1]


def test_flatness_kernels_agree():
    from gcs.flatness import _constants
    from gcs.flatness_flags import RATE_ROW
    from gcs.model import get_params

    aot, jit = _aot("flatness"), kernels.jit("flatness")
    traj = figure_eight()
    d = traj.evaluate(np.linspace(0, traj.duration, 500), 4)
    body, rotors = _constants(get_params("crazyflie2"), "x")
    args = (d[:, :, :3], d[:3, :, 3], *body, 1.0, *rotors)
    ra, rj = aot.flat_kernel(*args), jit.flat_kernel(*args)
    assert ra[-1] and rj[-1]  # the inputs were finite
    for a, j in zip(ra, rj):
        assert np.array_equal(a, j)
    assert ra[-2][RATE_ROW].any() and not ra[-2][RATE_ROW].all()  # |omega| > 1 rad/s at some samples


def test_stale_extension_is_not_used(monkeypatch, capsys):
    _aot("tsp")
    monkeypatch.delenv("GCS_NO_AOT", raising=False)
    monkeypatch.setattr(kernels, "source_hash", lambda group: -1)
    k = kernels.load("tsp")
    assert not k.__class__.__name__ == "module"  # the JIT namespace, not the extension
    assert "stale" in capsys.readouterr().err
    monkeypatch.setenv("GCS_NO_AOT", "1")
    assert kernels.load("flatness").flat_kernel is kernels.jit("flatness").flat_kernel


def test_extension_built_for_another_cpu_is_stale(monkeypatch, capsys):
    """The AOT build targets the host CPU: on a CPU with other instruction-set flags
    the extension could hit an illegal instruction, so it counts as stale."""
    _aot("flatness")
    monkeypatch.delenv("GCS_NO_AOT", raising=False)
    assert kernels.cpu_key()  # Linux: the flags of /proc/cpuinfo
    monkeypatch.setattr(kernels, "cpu_key", lambda: "0123456789abcdef")
    k = kernels.load("flatness")
    assert k.flat_kernel is kernels.jit("flatness").flat_kernel
    assert "stale" in capsys.readouterr().err


FAULTS_PROBE = """
import resource, sys
import numpy as np
from gcs.examples import figure_eight
from gcs.flatness import _kernels, flat_states
traj = figure_eight(); t = np.linspace(0.0, traj.duration, 10000); d = traj.evaluate(t)
pos, yaw = d[:, :, :3], d[:3, :, 3]
for _ in range(5):
    flat_states(pos, yaw)
f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    flat_states(pos, yaw)
aot = not hasattr(_kernels().flat_kernel, "py_func")
print(aot, (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 20)
"""


def test_kernel_outputs_do_not_page_fault_at_every_call():
    """In a process that loads the ahead-of-time kernels (as `gcs plan` does), freed
    kernel outputs stay in the heap for the next call (kernels.keep_freed_memory): a
    call of flatness on 10 000 samples page-faulted about 1 100 times before."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", FAULTS_PROBE], capture_output=True, text=True, timeout=300, check=True)
    aot, faults = out.stdout.split()
    if aot != "True":
        pytest.skip("the AOT flatness extension is not built (make setup builds it)")
    assert float(faults) < 50, faults
