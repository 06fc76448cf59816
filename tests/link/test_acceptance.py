"""The ground's twin of the vehicle's trajectory acceptance (gcs.link.acceptance) and
its agreement with the firmware's check (firmware/src/fc_accept.c through the
fc_accept command-line tool, built with the firmware): the issue 10 reproducers, real
trajectories, and random pieces of every type at several time scales must get the same
verdict, rule and piece index on both sides. Vehicle parameter set: crazyflie2 (the
smoothing filter a = 7.5, h = 0.02 s of (3.40))."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from gcs.examples import figure_eight
from gcs.link import acceptance as acc
from gcs.link.upload import BEZIER3, HOLD, POLY7, SINUSOID, Piece, pieces_from_trajectory
from gcs.examples import circle_trajectory

ROOT = Path(__file__).resolve().parents[2]


def fc_accept_binary() -> Path:
    """GCS_FC_ACCEPT, else next to GCS_SITL_BINARY's build, else build/firmware."""
    if os.environ.get("GCS_FC_ACCEPT"):
        return Path(os.environ["GCS_FC_ACCEPT"])
    if os.environ.get("GCS_SITL_BINARY"):
        return Path(os.environ["GCS_SITL_BINARY"]).resolve().parents[1] / "fc_accept"
    return ROOT / "build" / "firmware" / "fc_accept"


def hold(x, y, z, d, yaw=0.0):
    c = np.zeros(32)
    c[0], c[8], c[16], c[24] = x, y, z, yaw
    return Piece(HOLD, d, c)


def rest_to_rest(x0, x1, d, z=1.0):
    c = np.zeros((4, 8))
    c[0, 0] = x0
    c[0, 4:] = (x1 - x0) * np.array([35.0, -84.0, 70.0, -20.0]) / d ** np.arange(4, 8)
    c[2, 0] = z
    return Piece(POLY7, d, c.reshape(32))


def test_reproducer_hold_far_away_names_piece_and_rule():
    with pytest.raises(acc.AcceptanceError, match=r"piece 0: position x 3e\+38 m outside the flight volume") as e:
        acc.check_pieces([hold(3e38, 0.0, 1.0, 2.0)])
    assert e.value.refusal.rule == "volume" and e.value.refusal.axis == 0


def test_reproducer_scale_16_refused_scale_1_accepted():
    ps = [rest_to_rest(0.0, 1.0, 2.0)]
    acc.check_pieces(ps, scale=1.0)
    with pytest.raises(acc.AcceptanceError, match=r"^piece 0: \w+ [0-9.e+]+ m/s\^\d exceeds .* \(scale 16\)$"):
        acc.check_pieces(ps, scale=16.0)
    with pytest.raises(acc.AcceptanceError, match=r"time scale 17 outside \(0, 16\]"):
        acc.check_pieces(ps, scale=17.0)


def test_total_time_and_piece_errors():
    good = rest_to_rest(0.0, 0.5, 2.0)
    long = [hold(0.0, 0.0, 1.0, 3600.0), hold(0.0, 0.0, 1.0, 3600.0)]
    with pytest.raises(acc.AcceptanceError, match=r"piece 2: total duration 7202 s exceeds 4000 s"):
        acc.check_pieces([good] + long)
    bad = rest_to_rest(0.0, 0.5, 2.0)
    bad.coeffs = bad.coeffs.copy()
    bad.coeffs[17] = np.nan
    with pytest.raises(acc.AcceptanceError, match=r"piece 1: coefficient 1 of z is nan"):
        acc.check_pieces([good, bad])
    with pytest.raises(acc.AcceptanceError, match=r"piece 0: duration -1 s outside"):
        acc.check_pieces([Piece(POLY7, -1.0, np.zeros(32))])
    with pytest.raises(acc.AcceptanceError, match="1..64"):
        acc.check_pieces([])


def test_volume_from_a_room_and_the_acceleration_message():
    ps = [rest_to_rest(0.0, 3.0, 4.0)]
    acc.check_pieces(ps)
    room = type("Room", (), {"min": (-1.0, -1.0, 0.0), "max": (2.0, 1.0, 2.0)})()
    with pytest.raises(acc.AcceptanceError, match=r"position x 2\.\d+ m outside the flight volume \[-1, 2\] m"):
        acc.check_pieces(ps, volume=room)
    with pytest.raises(acc.InputError, match="finite min < max"):
        acc.check_pieces(ps, volume=((0, 0, 0), (0, 1, 1)))
    # a 3 m step through the smoothing filter: ~5.07 m/s^2 per metre (3.41), level: the
    # thrust rule |a + g e_z| = hypot(15.2, g) = 18 over 16
    with pytest.raises(acc.AcceptanceError, match=r"piece 1: acceleration 1\d\.\d+ m/s\^2 exceeds 16 m/s\^2 \(\|a \+ g e_z\|, the thrust rule\) at t=2\.\d\d s"):
        acc.check_pieces([hold(0.0, 0.0, 1.0, 2.0), hold(3.0, 0.0, 1.0, 3.0)])
    acc.check_pieces([hold(0.0, 0.0, 1.0, 2.0), hold(1.0, 0.0, 1.0, 3.0)])  # the unit step


def test_real_trajectories_accepted_at_their_scale():
    for traj in (circle_trajectory(), figure_eight()):
        acc.check_pieces(pieces_from_trajectory(traj))
    # the circle (radius 1 m, 2 rad/s: 4 m/s^2) played twice as fast needs 16 m/s^2
    with pytest.raises(acc.AcceptanceError, match=r"acceleration .* \(scale 2\)"):
        acc.check_pieces(pieces_from_trajectory(circle_trajectory()), scale=2.0)


# ---- agreement with the firmware ----

def random_piece(rng) -> Piece:
    typ = int(rng.integers(0, 4))
    d = float(rng.choice([0.05, 0.3, 1.0, 2.5, 6.0]) * rng.uniform(0.5, 1.5))
    c = np.zeros((4, 8))
    mag = rng.choice([0.05, 0.5, 3.0, 30.0])
    if typ == POLY7:
        c = rng.normal(0.0, 1.0, (4, 8)) * mag / np.maximum(d, 0.3) ** np.arange(8)
        c[2, 0] += 1.0
    elif typ == BEZIER3:
        c[:, :4] = rng.normal(0.0, mag, (4, 4))
        c[2, :4] += 1.0
    elif typ == SINUSOID:
        c[:, 0] = rng.normal(0.0, mag, 4)  # A
        c[:, 1] = rng.normal(0.0, 0.1 * mag, 4)  # B
        c[:, 2] = rng.normal(0.0, 1.0, 4) + np.array([0, 0, 1.5, 0])  # C
        c[:, 3] = rng.uniform(0, 1, 4)  # t0
        c[:, 4] = rng.choice([0.5, 2.0, 8.0]) * rng.uniform(0.5, 1.5, 4)  # omega
        c[:, 5] = rng.uniform(-3, 3, 4)  # phi
    else:
        c[:, 0] = rng.normal(0.0, mag, 4)
        c[2, 0] += 1.0
    return Piece(typ, d, c.reshape(32))


def cases():
    rng = np.random.default_rng(10)
    out = [([hold(3e38, 0.0, 1.0, 2.0)], 1.0),
           ([rest_to_rest(0.0, 1.0, 2.0)], 1.0), ([rest_to_rest(0.0, 1.0, 2.0)], 16.0),
           ([rest_to_rest(0.0, 0.5, 2.0), hold(0, 0, 1, 3600.0), hold(0, 0, 1, 3600.0)], 1.0),
           ([hold(0.0, 0.0, 1.0, 2.0), hold(3.0, 0.0, 1.0, 3.0)], 1.0),
           ([hold(0.0, 0.0, 1.0, 2.0), hold(1.0, 1.0, 2.0, 0.3), hold(-1.0, 0.0, 1.0, 3.0)], 1.0),
           (pieces_from_trajectory(circle_trajectory()), 1.0),
           (pieces_from_trajectory(circle_trajectory()), 2.0),
           (pieces_from_trajectory(figure_eight()), 0.5)]
    for _ in range(150):
        n = int(rng.integers(1, 5))
        out.append(([random_piece(rng) for _ in range(n)], float(rng.choice([0.5, 1.0, 1.0, 2.0, 16.0]))))
    return out


def c_verdicts(items) -> list[str]:
    exe = fc_accept_binary()
    if not exe.exists():
        pytest.fail(f"{exe}: the firmware's fc_accept is not built (make firmware, or set GCS_FC_ACCEPT)")
    lines = []
    for pieces, scale in items:
        lines.append(f"scale {scale!r}")
        for p in pieces:
            lines.append(f"piece {p.type} {p.duration32()!r} " + " ".join(repr(v) for v in p.coeffs32()))
        lines.append("check")
    r = subprocess.run([str(exe)], input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout.splitlines()


def test_c_and_python_agree_on_shared_cases():
    items = cases()
    verdicts = c_verdicts(items)
    assert len(verdicts) == len(items)
    accepted = refused = near = 0
    rules = set()
    for k, ((pieces, scale), cv) in enumerate(zip(items, verdicts)):
        py = acc.refusal(pieces, scale)
        words = cv.split()
        if py is None and words[0] == "accepted":
            accepted += 1
            continue
        if py is not None and words[0] == "refused" and (words[1], int(words[2])) == (py.rule, py.piece):
            refused += 1
            rules.add(py.rule)
            if py.rule not in ("piece", "total_time", "scale", "bounds"):
                assert float(words[4]) == pytest.approx(py.value, rel=1e-3, abs=1e-6), (k, cv)
            continue
        # float32 (C) against float64 (Python): only a case at a limit may differ
        lim = acc.DEFAULT_LIMITS
        assert _borderline(pieces, scale, lim), f"case {k}: C `{cv}`, Python {py}"
        near += 1
    # the cases exercise both verdicts and many rules
    assert accepted >= 20 and refused >= 60, (accepted, refused)
    assert {"volume", "speed", "acceleration", "jerk", "snap", "total_time"} <= rules, rules
    assert near <= 3


def _borderline(pieces, scale, lim) -> bool:
    """Whether the Python verdict flips with every limit moved by 0.1 %."""
    from dataclasses import replace
    tight = replace(lim, **{f: getattr(lim, f) * 0.999 for f in ("speed", "acceleration", "jerk", "snap", "yaw", "yaw_rate", "yaw_acceleration")})
    loose = replace(lim, **{f: getattr(lim, f) * 1.001 for f in ("speed", "acceleration", "jerk", "snap", "yaw", "yaw_rate", "yaw_acceleration")})
    return (acc.refusal(pieces, scale, tight) is None) != (acc.refusal(pieces, scale, loose) is None)
