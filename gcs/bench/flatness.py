"""`gcs bench flatness`: one flatness call on 10 000 samples (budget 2 ms, issue 15).

Stages: `kernel_*` is the fused compiled loop alone (attitude, rates, torques, rotor
speeds, PWM and limit checks, with its output allocation), timed in the same loop as
the whole call; the rest of a call is `flat_states`'s Python (checks, FlatStates).
The load average is quoted beside the times: on a shared machine the median grows
with it, the minimum much less."""

from __future__ import annotations

import os
import time

import numpy as np

from gcs.examples import figure_eight
from gcs import flatness
from gcs.flatness import flat_states
from gcs.model.params import get_params

NAME = "flatness"
HELP = "time of one flatness call on 10 000 samples (target <= 2 ms)"


def add_arguments(p) -> None:
    p.add_argument("--samples", type=int, default=10_000)
    p.add_argument("--repeats", type=int, default=50)
    p.add_argument("--params", default="crazyflie2")


def run(args) -> dict:
    traj = figure_eight()
    t = np.linspace(0.0, traj.duration, args.samples)
    d = traj.evaluate(t)
    pos, yaw = d[:, :, :3], d[:3, :, 3]
    flat_states(pos, yaw, args.params)  # warm up
    p = get_params(args.params)
    body, rotors = flatness._constants(p, p.configuration)
    kernel = flatness._kernels().flat_kernel
    times, kernel_times = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        flat_states(pos, yaw, args.params)
        t1 = time.perf_counter()
        kernel(pos, yaw, *body, np.inf, *rotors)
        times.append((t1 - t0) * 1e3)
        kernel_times.append((time.perf_counter() - t1) * 1e3)
    return {
        "samples": args.samples,
        "repeats": args.repeats,
        "params": args.params,
        "median_ms": round(float(np.median(times)), 3),
        "min_ms": round(float(np.min(times)), 3),
        "kernel_median_ms": round(float(np.median(kernel_times)), 3),
        "kernel_min_ms": round(float(np.min(kernel_times)), 3),
        "compiled": "aot" if not hasattr(kernel, "py_func") else "jit",
        "target_ms": 2.0,
        "load_average_1min": round(os.getloadavg()[0], 2),
    }
