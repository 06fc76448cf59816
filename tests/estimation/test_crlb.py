"""UWB CRLB (gcs.estimation.crlb, (6.42)-(6.43), (C.1)-(C.7)) and `gcs crlb`."""

import json
import subprocess
import sys

import numpy as np
import pytest

from gcs.errors import InputError
from gcs.estimation.crlb import crlb_map, fisher, rmse_bound
from gcs.sitl import UWB_ANCHORS_TABLE_6_1

A = np.array(UWB_ANCHORS_TABLE_6_1, float)


def test_toa_bound_is_inverse_fisher_of_the_ranges():
    # numerical Fisher information of the N ranges: sum grad d_i grad d_i^T / s^2
    p, s = np.array([0.4, -0.7, 1.2]), 0.08
    eps = 1e-6
    grads = []
    for a in A:
        g = [(np.linalg.norm(p + eps * e - a) - np.linalg.norm(p - eps * e - a)) / (2 * eps) for e in np.eye(3)]
        grads.append(g)
    G = np.array(grads)
    J = G.T @ G / s**2
    assert np.allclose(fisher(p, A, s), J, rtol=1e-6)
    assert rmse_bound(p[None], A, s)[0] == pytest.approx(np.sqrt(np.trace(np.linalg.inv(J))))


def test_tdoa_equals_toa_with_an_unknown_common_offset():
    # Thesis erratum check: the TDOA form is the position block of the TOA problem with a
    # common clock offset b as a fourth unknown (Schur complement of J_aug)
    p, s = np.array([1.1, 2.0, 0.8]), 0.08
    d = p - A
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    h = np.hstack([u, np.ones((len(A), 1))])
    Ja = h.T @ h / s**2
    schur = Ja[:3, :3] - np.outer(Ja[:3, 3], Ja[3, :3]) / Ja[3, 3]
    assert np.allclose(fisher(p, A, s, "tdoa"), schur, rtol=1e-9)
    # losing the offset can only cost information
    assert rmse_bound(p[None], A, s, "tdoa")[0] > rmse_bound(p[None], A, s, "toa")[0]


def test_bound_scales_with_sigma_and_is_infinite_when_singular():
    p = np.array([[0.0, 0.0, 1.0]])
    assert rmse_bound(p, A, 0.16)[0] == pytest.approx(2 * rmse_bound(p, A, 0.08)[0])
    two = A[:2]
    assert np.isinf(rmse_bound(p, two, 0.08)[0])
    with pytest.raises(InputError, match="--sigma"):
        rmse_bound(p, A, 0.0)


def test_map_layout_rows_are_y():
    m = crlb_map(A, 1.0, 0.08, 0.5)
    assert len(m["rmse_bound_m"]) == len(m["y"]) and len(m["rmse_bound_m"][0]) == len(m["x"])
    i, j = 3, 5
    want = rmse_bound(np.array([[m["x"][j], m["y"][i], 1.0]]), A, 0.08)[0]
    assert m["rmse_bound_m"][i][j] == pytest.approx(want)
    # inside the anchors' hull the bound is lower than far outside it
    assert min(v for r in m["rmse_bound_m"] for v in r) < m["rmse_bound_m"][0][0]


def _gcs(*args):
    return subprocess.run([sys.executable, "-m", "gcs.cli", *args], capture_output=True, text=True)


def test_cli_table_6_1_at_1m(tmp_path):
    r = _gcs("crlb", "missions/demo.json", "--height", "1", "--sigma", "0.08", "--grid", "0.5", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["z"] == 1.0 and doc["mode"] == "toa" and doc["anchors"] == A.tolist()
    anchors = tmp_path / "a.json"
    anchors.write_text(json.dumps({"anchors": [{"id": "A", "position": [0, 0, 3]}, {"id": "A", "position": [1, 0, 3]}]}))
    r = _gcs("crlb", str(anchors))
    assert r.returncode == 2 and "anchors[1].id: duplicate" in r.stderr
    r = _gcs("crlb", "missions/demo.json", "--grid", "0.001")
    assert r.returncode == 2 and "--grid" in r.stderr
