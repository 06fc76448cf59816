"""`gcs bench tsp` (gcs.bench.tsp): instances of a size do not depend on the other
sizes asked for, and repeated runs are counted and compared run by run."""

import argparse

import numpy as np
import pytest

from gcs.bench import tsp as bench


def _args(**kw):
    a = dict(instances=3, large_instances=1, sizes="20", seed=2017, ga_max_n=0, repeats=None)
    a.update(kw)
    return argparse.Namespace(**a)


def test_instances_of_a_size_are_the_same_whatever_sizes_are_drawn():
    alone = bench._instances(_args(), 20)
    after_others = bench._instances(_args(sizes="30,20"), 20)
    other_seed = bench._instances(_args(seed=2018), 20)
    assert all(np.array_equal(a, b) for a, b in zip(alone, after_others))
    assert not np.array_equal(alone[0], other_seed[0])
    assert not np.array_equal(alone[0], bench._instances(_args(), 30)[0][:20, :20])


def test_repeated_runs_are_counted_and_each_is_gauged_against_its_instance():
    pytest.importorskip("fast_tsp")
    rows, inst = bench._size_rows(_args(repeats=2), 20)
    ils, peer, ga = rows
    assert (ils["solver"], ils["instances"], ils["runs"]) == ("ils", 3, 6)
    assert (peer["instances"], peer["runs"]) == (3, 6)
    assert "skipped" in ga
    assert len(inst) == 3
    # gaps are taken against each run's own instance: never below the reference
    # by more than the reference's integer rounding
    assert ils["mean_gap_pct"] > -0.01 and peer["mean_gap_pct"] > -0.01
    assert ils["mean_reference"] == pytest.approx(np.mean(bench._references(20, inst)[0]), rel=1e-6)


def test_runs_default_to_one_below_the_large_sizes():
    rows, _ = bench._size_rows(_args(instances=2), 20)
    assert rows[0]["runs"] == 2
    assert bench.LARGE_REPEATS > 1


def test_repeats_below_one_are_refused_by_name():
    p = argparse.ArgumentParser()
    bench.add_arguments(p)
    assert p.parse_args(["--repeats", "2"]).repeats == 2
    with pytest.raises(SystemExit):
        p.parse_args(["--repeats", "0"])


def test_the_peer_row_compares_the_two_solvers_run_by_run(monkeypatch):
    # a stand-in for fast_tsp (this test is about the pairing, not about fast_tsp): the
    # tour 0, 1, ..., N-1 of the instance it is given, far longer than the ILS's tours
    def identity_tour(c, seconds):
        return float(sum(c[i, (i + 1) % len(c)] for i in range(len(c)))), 1e3 * seconds

    monkeypatch.setattr(bench, "_fast_tsp", identity_tour)
    rows, inst = bench._size_rows(_args(repeats=2), 20)
    peer = rows[1]
    runs = [(k + 1000 * r, c) for r in range(2) for k, c in enumerate(inst)]
    d = np.array([100 * (bench.tsp.solve(c, seed=s).cost / identity_tour(c, 0)[0] - 1) for s, c in runs])
    assert peer["ils_vs_fast_tsp_pct"] == pytest.approx(d.mean(), abs=1e-4) and d.mean() < -10
    assert peer["ils_vs_fast_tsp_stderr_pct"] == pytest.approx(d.std(ddof=1) / np.sqrt(6), abs=1e-4)
    assert peer["ils_shorter_tie_longer"] == "6/0/0"


def test_paired_difference_counts_ties_and_gives_no_error_from_one_run():
    one = bench._paired(np.array([10.0]), np.array([10.0]))
    assert one["ils_shorter_tie_longer"] == "0/1/0" and one["ils_vs_fast_tsp_stderr_pct"] is None
    three = bench._paired(np.array([9.9, 10.0, 10.2]), np.array([10.0, 10.0, 10.0]))
    assert three["ils_shorter_tie_longer"] == "1/1/1"
    assert three["ils_vs_fast_tsp_pct"] == pytest.approx((-1.0 + 0.0 + 2.0) / 3, abs=1e-4)
