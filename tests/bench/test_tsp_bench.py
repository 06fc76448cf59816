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
