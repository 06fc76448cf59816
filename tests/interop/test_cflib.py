"""`gcs export --format cflib`: the bytes cflib's own Poly4D packer would put in the
Crazyflie's trajectory memory (cflib is a test dependency)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gcs.interop import cflib as cf
from gcs.trajectory import Trajectory, read_csv, to_csv_text, write_csv

mem = pytest.importorskip("cflib.crazyflie.mem.trajectory_memory")

FIG8 = Path(__file__).resolve().parents[2] / "missions" / "figure8.csv"


def gcs(*args):
    return subprocess.run([sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True, timeout=120)


class _Capture:
    """Stands in for cflib's memory handler: keeps what write_data would send."""

    def __init__(self):
        self.writes = []

    def write(self, memory, addr, data, flush_queue=False, progress_cb=None):
        self.writes.append((addr, bytes(data)))
        return True


def cflib_bytes(traj: Trajectory) -> bytes:
    pieces = []
    for d, c in zip(traj.durations, traj.coeffs):
        polys = [mem.Poly4D.Poly([float(v) for v in c[a]]) for a in range(4)]
        pieces.append(mem.Poly4D(float(d), *polys))
    tm = mem.TrajectoryMemory(id=1, type=0x12, size=cf.MEMORY_BYTES, mem_handler=_Capture())
    tm.trajectory = pieces
    n = tm.write_data(lambda *a: None)
    (addr, data), = tm.mem_handler.writes
    assert addr == 0 and n == len(data)
    return data


def test_pack_matches_cflib_on_the_figure_eight():
    traj = read_csv(FIG8)
    assert cf.pack(traj) == cflib_bytes(traj)
    assert len(cf.pack(traj)) == traj.pieces * cf.PIECE_BYTES


def test_pack_matches_cflib_with_yaw_and_random_pieces(yaw_trajectory):
    assert cf.pack(yaw_trajectory) == cflib_bytes(yaw_trajectory)
    rng = np.random.default_rng(4)
    t = Trajectory(rng.uniform(0.05, 3.0, 31), rng.normal(0, 10.0, (31, 4, 8)))
    assert cf.pack(t) == cflib_bytes(t)  # exactly the 31 pieces that fit


def test_lower_degree_is_padded_with_zero_coefficients():
    rng = np.random.default_rng(5)
    c = rng.normal(size=(3, 4, 4))  # cubic pieces
    t = Trajectory([1.0, 0.5, 2.0], c)
    padded = np.zeros((3, 4, 8))
    padded[:, :, :4] = c
    assert cf.pack(t) == cflib_bytes(Trajectory(t.durations, padded))


def test_unpack_inverts_pack_to_float32():
    t = read_csv(FIG8)
    back = cf.unpack(cf.pack(t))
    assert np.allclose(back.coeffs, t.coeffs, rtol=1e-6, atol=1e-6)
    assert np.allclose(back.durations, t.durations, rtol=1e-7)


def test_cli_writes_the_cflib_bytes(tmp_path):
    out = tmp_path / "f8.bin"
    r = gcs("export", str(FIG8), "--format", "cflib", "-o", str(out), "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert out.read_bytes() == cflib_bytes(read_csv(FIG8))
    assert doc["bytes"] == out.stat().st_size and doc["pieces"] == read_csv(FIG8).pieces


def test_cli_reads_every_csv_dialect(tmp_path, yaw_trajectory, capsys):
    from gcs.cli import main

    text = to_csv_text(yaw_trajectory)
    header, *rows = text.splitlines()
    dialects = {
        "canonical": text,
        "capitalised": "D" + text[1:],
        "hash": "# " + text,
        "trailing": "\n".join(line + "," for line in text.splitlines()) + "\n",
        "noheader": "\n".join(rows) + "\n",
    }
    want = cflib_bytes(yaw_trajectory)
    for name, body in dialects.items():
        p = tmp_path / f"{name}.csv"
        p.write_text(body)
        out = tmp_path / f"{name}.bin"
        assert main(["export", str(p), "--format", "cflib", "-o", str(out)]) == 0, (name, capsys.readouterr().err)
        assert out.read_bytes() == want, name
        # and --format csv writes the canonical dialect back
        c = tmp_path / f"{name}.out.csv"
        assert main(["export", str(p), "--format", "csv", "-o", str(c)]) == 0
        assert c.read_text().splitlines()[0] == header


def test_more_than_31_pieces_is_exit_2_naming_the_limit(tmp_path):
    rng = np.random.default_rng(6)
    t = Trajectory(np.full(32, 0.5), rng.normal(size=(32, 4, 8)))
    p = tmp_path / "long.csv"
    write_csv(p, t)
    out = tmp_path / "long.bin"
    r = gcs("export", str(p), "--format", "cflib", "-o", str(out))
    assert r.returncode == 2
    assert "long.csv" in r.stderr and "32 pieces" in r.stderr and "4096-byte" in r.stderr and "at most 31" in r.stderr
    assert not out.exists()


def test_values_beyond_float32_are_named(tmp_path):
    c = np.zeros((2, 4, 8))
    c[1, 2, 5] = 1e39
    p = tmp_path / "huge.csv"
    write_csv(p, Trajectory([1.0, 1.0], c))
    r = gcs("export", str(p), "--format", "cflib", "-o", str(tmp_path / "x.bin"))
    assert r.returncode == 2 and "huge.csv: piece 2: z^5" in r.stderr


def test_bad_csv_is_exit_2_naming_the_line(tmp_path):
    p = tmp_path / "bad.csv"
    text = to_csv_text(read_csv(FIG8)).splitlines()
    text[2] = text[2].replace(",", ",x", 1)
    p.write_text("\n".join(text))
    r = gcs("export", str(p), "--format", "cflib", "-o", str(tmp_path / "x.bin"))
    assert r.returncode == 2 and "bad.csv: line 3" in r.stderr
