"""The Python side of the firmware: shared test vectors (gcs.vectors) and the
firmware benchmark (gcs.bench.firmware). The C side is tested by ctest."""

from __future__ import annotations

import shutil
import subprocess
from argparse import Namespace
from pathlib import Path

import numpy as np
import pytest

from gcs import vectors

ROOT = Path(__file__).resolve().parents[2]


def _blocks(path: Path) -> dict:
    out, lines = {}, [l for l in path.read_text().splitlines() if l and not l.startswith("#")]
    i = 0
    while i < len(lines):
        name, r, c = lines[i].split()
        r, c = int(r), int(c)
        out[name] = np.array([[float(x) for x in lines[i + 1 + k].split()] for k in range(r)])
        assert out[name].shape == (r, c)
        i += 1 + r
    return out


def test_vectors_files_and_shapes(tmp_path):
    paths = vectors.write_all(tmp_path)
    assert sorted(p.name for p in paths) == ["flatness.txt", "power.txt", "traj_eval.txt"]
    for p in paths:
        assert "# params crazyflie2" in p.read_text()
    t = _blocks(tmp_path / "traj_eval.txt")
    assert t["pieces"].shape[1] == 33 and t["samples"].shape[1] == 19
    assert t["pieces"].shape[0] <= 64  # fits the firmware's trajectory memory
    f = _blocks(tmp_path / "flatness.txt")["samples"]
    assert f.shape[1] == 34 and f.shape[0] > 50
    # hover row: thrust m g, level attitude at the yaw
    assert f[0, 12] == pytest.approx(0.027 * 9.81, rel=1e-6)
    np.testing.assert_allclose(np.linalg.norm(f[:, 13:17], axis=1), 1.0, atol=1e-8)
    assert np.all(f[:, 13] >= 0)
    p = _blocks(tmp_path / "power.txt")
    assert set(p) == {"x", "plus"}
    for b in p.values():
        assert np.all((b[:, 4:8] >= 0) & (b[:, 4:8] <= 2500.0))
        assert np.all((b[:, 8:12] >= 0) & (b[:, 8:12] <= 1.0))


def test_vectors_are_deterministic_and_float32_inputs(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    vectors.write_all(a)
    vectors.write_all(b)
    for name in ("traj_eval.txt", "flatness.txt", "power.txt"):
        assert (a / name).read_text() == (b / name).read_text()
    f = _blocks(a / "flatness.txt")["samples"][:, :12]
    # printed with 9 digits (relative 5e-9), the inputs are float32 values (spacing 6e-8)
    np.testing.assert_allclose(f, f.astype(np.float32).astype(np.float64), rtol=1e-8, atol=1e-30)


def test_vectors_cli(tmp_path):
    r = subprocess.run(
        [str(ROOT / ".venv" / "bin" / "python"), "-m", "gcs.vectors", str(tmp_path / "v")],
        capture_output=True, text=True, cwd=ROOT,
    )
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "v" / "flatness.txt").exists()


@pytest.mark.skipif(shutil.which("valgrind") is None or shutil.which("cmake") is None,
                    reason="needs cmake and valgrind")
def test_bench_firmware_reports_the_issue_figures():
    from gcs.bench import firmware

    r = firmware.run(Namespace(ticks=50, no_build=False))
    assert r["params"] == "crazyflie2"
    assert r["mode"] == "follow"
    assert r["scalar_updates_per_tick"] == 3.0 and r["rejected_per_tick"] == 0.0
    assert 1000 < r["instructions_per_tick"] <= 20_000
    split = r["per_module"]
    for m in ("ekf_predict", "ekf_updates", "trajectory_commander", "flatness", "se3", "power_distribution"):
        assert split[m] > 0, m
    assert sum(split.values()) == pytest.approx(r["instructions_per_tick"], abs=1.0)
    m4 = r["m4"]
    if shutil.which("arm-none-eabi-gcc"):
        assert m4["elf"].endswith("fc_m4.elf")
        assert m4["flash_text_rodata"] <= 64 * 1024 and m4["ram_data_bss"] <= 32 * 1024
        assert m4["text"] > 0 and m4["bss"] > 0
