import json
import math

import numpy as np
import pytest

from gcs.cli import main
from gcs.errors import InputError
from gcs.examples import figure_eight
from gcs.trajectory import CSV_COLUMNS, Trajectory, hermite_piece, read_csv, to_csv_text, write_csv


def test_evaluate_matches_polynomial_derivatives():
    rng = np.random.default_rng(0)
    c = rng.normal(size=(3, 4, 8))
    traj = Trajectory([0.5, 1.0, 0.7], c)
    t = np.array([0.2, 0.9, 2.1])
    d = traj.evaluate(t, derivatives=4)
    for i, (k, tau) in enumerate([(0, 0.2), (1, 0.4), (2, 0.6)]):
        for axis in range(4):
            poly = np.polynomial.Polynomial(c[k, axis])
            for r in range(5):
                assert d[r, i, axis] == pytest.approx(poly.deriv(r)(tau) if r else poly(tau), rel=1e-12, abs=1e-12)


def test_hermite_pieces_are_continuous_to_jerk():
    traj = figure_eight()
    knots = traj.starts[1:-1]
    left = traj.evaluate(knots - 1e-9, 3)
    right = traj.evaluate(knots + 1e-9, 3)
    np.testing.assert_allclose(left, right, atol=1e-5)
    start = np.random.default_rng(1).normal(size=(4, 2))
    end = np.random.default_rng(2).normal(size=(4, 2))
    c = hermite_piece(start, end, 1.3)
    for axis in range(2):
        poly = np.polynomial.Polynomial(c[axis])
        for r in range(4):
            f = poly.deriv(r) if r else poly
            assert f(0.0) == pytest.approx(start[r, axis])
            assert f(1.3) == pytest.approx(end[r, axis])


def test_restricted_matches_the_original():
    t = figure_eight()
    r = t.restricted(1.3, 7.7)
    assert r.duration == pytest.approx(6.4)
    s = np.linspace(0, r.duration, 200)
    np.testing.assert_allclose(r.evaluate(s, 4), t.evaluate(s + 1.3, 4), atol=1e-9)
    with pytest.raises(ValueError):
        t.restricted(9.0, 10.0)


def test_csv_round_trip_is_exact(tmp_path):
    traj = figure_eight()
    path = tmp_path / "t.csv"
    write_csv(path, traj)
    assert path.read_text().splitlines()[0] == ",".join(CSV_COLUMNS)
    back = read_csv(path)
    np.testing.assert_array_equal(back.coeffs, traj.coeffs)
    np.testing.assert_array_equal(back.durations, traj.durations)


@pytest.mark.parametrize("dialect", ["canonical", "capital", "hash", "trailing", "noheader"])
def test_csv_dialects(tmp_path, dialect):
    traj = figure_eight(pieces=4)
    lines = to_csv_text(traj).splitlines()
    header, rows = lines[0], lines[1:]
    if dialect == "capital":
        header = header.replace("duration", "Duration")
    elif dialect == "hash":
        header = "# " + header
    elif dialect == "trailing":
        header, rows = header + ",", [r + "," for r in rows]
    text = "\n".join(([] if dialect == "noheader" else [header]) + rows) + "\n"
    path = tmp_path / "t.csv"
    path.write_text(text)
    np.testing.assert_array_equal(read_csv(path).coeffs, traj.coeffs)


def test_csv_errors_name_file_and_line(tmp_path):
    path = tmp_path / "bad.csv"
    lines = to_csv_text(figure_eight(pieces=3)).splitlines()
    lines[2] = lines[2].replace(lines[2].split(",")[3], "abc", 1)
    path.write_text("\n".join(lines))
    with pytest.raises(InputError, match=r"bad.csv: line 3: 'abc' is not a number"):
        read_csv(path)
    path.write_text("1.0,2.0\n")
    with pytest.raises(InputError, match=r"line 1: expected 33 numbers, got 2"):
        read_csv(path)
    path.write_text(",".join(["0"] * 33) + "\n")
    with pytest.raises(InputError, match=r"line 1: duration must be > 0"):
        read_csv(path)
    with pytest.raises(InputError, match=r"cannot read"):
        read_csv(tmp_path / "missing.csv")


def test_failed_write_keeps_the_old_file(tmp_path, monkeypatch):
    path = tmp_path / "t.csv"
    write_csv(path, figure_eight(pieces=2))
    before = path.read_text()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr("os.fsync", boom)
    with pytest.raises(OSError):
        write_csv(path, figure_eight(pieces=5))
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]


def test_cli_flatness_json_contract(tmp_path, capsys):
    path = tmp_path / "t.csv"
    write_csv(path, figure_eight())
    assert main(["flatness", str(path), "--rate", "20", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    n = len(doc["t"])
    assert doc["params"] == "crazyflie2" and n == 161
    shapes = {"position": 3, "quaternion": 4, "omega": 3, "alpha": 3, "torque": 3, "rotor_speed": 4}
    for key, width in shapes.items():
        assert np.shape(doc[key]) == (n, width), key
    assert len(doc["thrust"]) == n and len(doc["feasible"]) == n and all(doc["feasible"])
    np.testing.assert_allclose(np.linalg.norm(doc["quaternion"], axis=1), 1.0, atol=1e-8)
    # at rest at the start: hover thrust, level
    assert doc["thrust"][0] == pytest.approx(0.027 * 9.81, rel=1e-6)
    assert doc["quaternion"][0][0] == pytest.approx(math.cos(0.0), abs=1e-6)


def test_cli_flatness_bad_input_exit_2(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("duration,x^0\n")
    assert main(["flatness", str(path), "--json"]) == 2
    assert "bad.csv: line 1" in capsys.readouterr().err
    assert main(["flatness", str(path), "--params", "thesis", "--rate", "-1"]) == 2
