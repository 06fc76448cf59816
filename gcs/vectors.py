"""Shared test vectors: the Python side (gcs.trajectory, gcs.flatness, gcs.model.rotors)
writes reference values that the C flight core's tests (firmware/tests/test_vectors.c)
read and must match to float32 tolerance (relative 1e-4).

    python -m gcs.vectors build/vectors

Every file is plain text the C side parses with fscanf: comment lines start with '#',
then `<name> <rows> <cols>` headers each followed by `rows` lines of `cols` numbers.
Inputs are rounded to float32 before the reference is computed, so both sides start
from the same numbers. Each file names the parameter set it used.

Files:
- traj_eval.txt: a POLY7 trajectory (`pieces`: duration, then 8 coefficients of x, y,
  z, yaw) and `samples`: t, then position derivatives 0..4 (x, y, z each) and yaw
  derivatives 0..2 (19 columns).
- flatness.txt: `samples` of inputs acc(3) jerk(3) snap(3) yaw yaw_rate yaw_acc, then
  outputs thrust, q(w, x, y, z; w >= 0), omega(3), alpha(3), torque(3), rotor speed(4),
  pwm(4) (34 columns).
- power.txt: `x` and `plus` samples: thrust, torque(3), then rotor speed(4) after
  S_Omega and pwm(4) (12 columns).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from gcs.flatness import flat_states
from gcs.model.params import get_params
from gcs.model.rotors import rotor_speeds, rotor_thrust_to_duty
from gcs.trajectory import Trajectory

PARAMS = "crazyflie2"


def _f32(a):
    return np.asarray(a, dtype=np.float32).astype(np.float64)


def _block(name: str, rows: np.ndarray) -> str:
    rows = np.atleast_2d(rows)
    lines = [f"{name} {rows.shape[0]} {rows.shape[1]}"]
    lines += [" ".join(f"{v:.9g}" for v in r) for r in rows]
    return "\n".join(lines) + "\n"


def _header(what: str) -> str:
    return f"# gcs shared test vectors: {what}\n# params {PARAMS}\n"


def trajectory_vectors(rng: np.random.Generator) -> str:
    K = 5
    durations = _f32(rng.uniform(0.5, 2.0, K))
    coeffs = rng.normal(0.0, 1.0, (K, 4, 8)) / (1.0 + np.arange(8)) ** 2
    coeffs = _f32(coeffs)
    traj = Trajectory(durations, coeffs)
    # strictly inside pieces, away from the boundaries (the C side locates pieces in
    # integer microseconds), plus the clamped end
    t = np.sort(rng.uniform(0.0, traj.duration, 60))
    starts = traj.starts
    t = np.array([x for x in t if np.min(np.abs(starts - x)) > 1e-4])
    t = np.append(_f32(t), traj.duration + 1.0)
    ev = traj.evaluate(t, derivatives=4)  # (5, N, 4)
    cols = [t[:, None]]
    for d in range(5):
        cols.append(ev[d, :, :3])
    for d in range(3):
        cols.append(ev[d, :, 3:4])
    samples = np.hstack(cols)
    pieces = np.hstack([durations[:, None], coeffs.reshape(K, 32)])
    return _header("POLY7 trajectory evaluation") + _block("pieces", pieces) + _block("samples", samples)


def flatness_vectors(rng: np.random.Generator) -> str:
    p = get_params(PARAMS)
    n = 80
    acc = rng.normal(0.0, 3.0, (n, 3))
    jerk = rng.normal(0.0, 5.0, (n, 3))
    snap = rng.normal(0.0, 20.0, (n, 3))
    yaw = rng.uniform(-3.0, 3.0, n)
    yaw_rate = rng.normal(0.0, 1.0, n)
    yaw_acc = rng.normal(0.0, 2.0, n)
    # the hover point and a pure yaw spin
    acc[0] = jerk[0] = snap[0] = 0.0
    acc[1] = jerk[1] = snap[1] = 0.0
    yaw_rate[1] = 2.0
    acc, jerk, snap = _f32(acc), _f32(jerk), _f32(snap)
    yaw, yaw_rate, yaw_acc = _f32(yaw), _f32(yaw_rate), _f32(yaw_acc)
    pos = np.zeros((5, n, 3))
    pos[2], pos[3], pos[4] = acc, jerk, snap
    fs = flat_states(pos, np.stack([yaw, yaw_rate, yaw_acc]), PARAMS)
    keep = ~fs.singular
    q = fs.quaternion * np.where(fs.quaternion[:, :1] < 0, -1.0, 1.0)  # w >= 0 like the C side
    rows = np.hstack(
        [acc, jerk, snap, yaw[:, None], yaw_rate[:, None], yaw_acc[:, None],
         fs.thrust[:, None], q, fs.omega, fs.alpha, fs.torque, fs.rotor_speed, fs.pwm]
    )[keep]
    return _header(f"flatness (3.7)-(3.30), rotor speeds and PWM (4.1), configuration {p.configuration}") + _block("samples", rows)


def power_vectors(rng: np.random.Generator) -> str:
    p = get_params(PARAMS)
    out = _header("power distribution (4.1) with S_Omega")
    n = 60
    T = rng.uniform(0.05, 0.6, n)
    tau = rng.normal(0.0, 1.0, (n, 3)) * np.array([2e-3, 2e-3, 2e-4])
    T[0], tau[0] = p.mass * p.gravity, 0.0
    T, tau = _f32(T), _f32(tau)
    wrench = np.hstack([T[:, None], tau])
    for name, cfg in (("x", "x"), ("plus", "+")):
        omega, _ = rotor_speeds(wrench, p, cfg)
        pwm = rotor_thrust_to_duty(p.k * omega**2, p)
        out += _block(name, np.hstack([wrench, omega, pwm]))
    return out


def write_all(directory: "str | Path", seed: int = 4) -> list[Path]:
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    files = {
        "traj_eval.txt": trajectory_vectors(rng),
        "flatness.txt": flatness_vectors(rng),
        "power.txt": power_vectors(rng),
    }
    paths = []
    for name, text in files.items():
        path = d / name
        tmp = path.with_suffix(".tmp")
        tmp.write_text(text)
        tmp.replace(path)
        paths.append(path)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m gcs.vectors", description=__doc__.split("\n\n")[0])
    ap.add_argument("directory", nargs="?", default="build/vectors")
    ap.add_argument("--seed", type=int, default=4)
    args = ap.parse_args(argv)
    for path in write_all(args.directory, args.seed):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
