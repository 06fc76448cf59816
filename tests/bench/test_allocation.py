"""`gcs bench allocation` (gcs.bench.allocation): pyvrp is given the same instance as
ours (the depot and every job), so its figures are comparable."""

import numpy as np
import pytest

from gcs.bench import allocation as bench
from gcs.planning import tsp

pytest.importorskip("pyvrp")


def test_pyvrp_sees_every_job():
    """Uncapped, the least total distance of a fleet sharing a depot is the single
    tour through all jobs (triangle inequality); a job left out would make it shorter."""
    n_jobs, V = 7, 3
    _, dist = bench.instance(n_jobs, V, 5)
    ok, longest, total, _ = bench._pyvrp(dist, n_jobs, V, None, 0.3, 0)
    exact = tsp.held_karp(dist[V - 1:, V - 1:], closed=True).cost
    assert ok
    assert total == pytest.approx(exact, abs=1e-2)
    assert longest <= total + 1e-9
