"""`gcs bench controllability`: the experiment of (2.54), the fraction of random
linearisations of the Tait-Bryan model with full controllability rank, with and
without the gimbal-lock guard (2.24)."""

from __future__ import annotations

import time

from gcs.model.controllability import full_rank_fraction

NAME = "controllability"
HELP = "fraction of 1e5 random Tait-Bryan linearisations with full rank (thesis: about 0.9)"


def add_arguments(p) -> None:
    p.add_argument("--samples", type=int, default=100_000)
    p.add_argument("--params", default="crazyflie2")
    p.add_argument("--seed", type=int, default=0)


def run(args) -> dict:
    rows = []
    for guard in (None, 0.1, 0.2):
        for criterion in ("raw", "equilibrated"):
            t0 = time.perf_counter()
            r = full_rank_fraction(args.samples, args.params, guard, criterion, args.seed)
            rows.append({"guard_eps": guard, "criterion": criterion, **r,
                         "seconds": round(time.perf_counter() - t0, 1)})
    return {
        "samples": args.samples,
        "params": args.params,
        "distribution": "eta ~ U(0, 2pi), eta_dot ~ U(-1, 1), T ~ U(0.1, 0.5), zero torques (2.54)",
        "criteria": {
            "raw": "singular values above max(size) * eps * sigma_max (numpy/Matlab rank default)",
            "equilibrated": "rows and columns scaled to unit norm, then above 1e-8 * sigma_max",
        },
        "thesis_fraction": 0.9,
        "rows": rows,
    }
