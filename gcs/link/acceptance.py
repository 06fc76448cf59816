"""The vehicle's trajectory acceptance on the ground: the same rules as the firmware
(firmware/src/fc_accept.c, limits in firmware/include/fc_accept.h), applied to the
ground's piece list (gcs.link.upload.Piece) before anything is uploaded.

A trajectory is accepted only if every piece, over its whole duration, at the time
scale it will be played at (derivative k scales by scale^k), is finite, inside the
flight volume (an axis-aligned box) and within the speed, thrust (|a + g e_z|, the
rule "acceleration"), jerk, snap and yaw bounds; HOLD pieces are run through the
on-board smoothing filter (3.36)-(3.40) as the player steps it. POLY7 / BEZIER3 (3.42)-(3.43) / SINUSOID (3.44) pieces are
bounded on FC_ACCEPT_INTERVALS intervals by the Taylor series about each midpoint with
absolute values (exact for the polynomials; the sinusoid adds its remainder), so the
bound holds between samples too. The limits come from firmware/shared/facts.toml (the
one place they live; the C side's fc_shared.h is generated from it); `check_pieces` raises AcceptanceError naming the piece and the rule, e.g.
"piece 3: acceleration 41.2 m/s^2 exceeds 16 m/s^2 (|a + g e_z|, the thrust rule) at t=0.12 s
(scale 16)".

The firmware computes in float32 and this module in float64 (from the float32 values
the dialect carries), so a case within ~1e-4 of a limit may go either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from gcs import facts
from gcs.errors import InputError
from gcs.facts import BEZIER3, HOLD, POLY7, SINUSOID

_F32 = np.float32
_A = facts.ACCEPTANCE
# our firmware's trajectory memory; a vehicle tells its own (gcs.link.upload.query_capacity)
CAPACITY = facts.TRAJ_CAPACITY
PIECE_MAX_DURATION = facts.PIECE_MAX_DURATION
MAX_TOTAL_US = facts.TRAJ_MAX_TOTAL_US
SCALE_MAX = float(_A["scale_max"])
INTERVALS = int(_A["intervals"])
SETTLE_STEPS = int(_A["settle_steps"])
GRAVITY = facts.ACCEPTANCE_GRAVITY  # of the thrust rule: the parameter sets' gravity

UNITS = {"volume": "m", "speed": "m/s", "acceleration": "m/s^2", "jerk": "m/s^3",
         "snap": "m/s^4", "yaw": "rad", "yaw_rate": "rad/s", "yaw_acceleration": "rad/s^2"}


@dataclass(frozen=True)
class Limits:
    volume_min: tuple
    volume_max: tuple
    speed: float
    acceleration: float
    jerk: float
    snap: float
    yaw: float
    yaw_rate: float
    yaw_acceleration: float
    smooth_a: float
    smooth_h: float

    @classmethod
    def from_facts(cls, a: dict = _A) -> "Limits":
        """The firmware's defaults (facts.toml [acceptance])."""
        f = {k: float(v) for k, v in a.items() if not isinstance(v, list)}
        return cls(tuple(map(float, a["limit_volume_min"])), tuple(map(float, a["limit_volume_max"])),
                   f["limit_speed"], f["limit_acceleration"], f["limit_jerk"], f["limit_snap"],
                   f["limit_yaw"], f["limit_yaw_rate"], f["limit_yaw_acceleration"],
                   f["smooth_a"], f["smooth_h"])

    def with_volume(self, volume) -> "Limits":
        """volume: ((xmin, ymin, zmin), (xmax, ymax, zmax)) or an object with .min/.max
        (a mission's room)."""
        lo, hi = (volume.min, volume.max) if hasattr(volume, "min") else volume
        lo, hi = tuple(float(v) for v in lo), tuple(float(v) for v in hi)
        if len(lo) != 3 or len(hi) != 3 or not all(math.isfinite(v) for v in lo + hi) \
                or not all(a < b for a, b in zip(lo, hi)):
            raise InputError(f"flight volume {lo}..{hi}: wants finite min < max on x, y, z")
        return replace(self, volume_min=lo, volume_max=hi)


DEFAULT_LIMITS = Limits.from_facts()


@dataclass
class Refusal:
    rule: str
    piece: int
    value: float
    limit: float
    t: float
    scale: float
    axis: int = 0
    detail: str = ""

    def message(self, limits: Limits = DEFAULT_LIMITS) -> str:
        where = f"piece {self.piece}: " if self.piece >= 0 else ""
        at = f" at t={self.t:.2f} s (scale {self.scale:g})"
        if self.rule == "volume":
            lo, hi = limits.volume_min[self.axis], limits.volume_max[self.axis]
            return (f"{where}position {'xyz'[self.axis]} {self.value:.4g} m outside the flight "
                    f"volume [{lo:g}, {hi:g}] m{at}")
        if self.rule in UNITS:
            u = UNITS[self.rule]
            what = " (|a + g e_z|, the thrust rule)" if self.rule == "acceleration" else ""
            return f"{where}{self.rule.replace('_', ' ')} {self.value:.4g} {u} exceeds {self.limit:g} {u}{what}{at}"
        if self.rule == "nonfinite":
            return f"{where}evaluates to {self.value} ({'x y z yaw'.split()[self.axis]}){at}"
        if self.rule == "total_time":
            return f"{where}total duration {self.value:.6g} s exceeds {self.limit:g} s"
        return where + self.detail


class AcceptanceError(InputError):
    def __init__(self, refusal: Refusal, limits: Limits = DEFAULT_LIMITS):
        super().__init__(refusal.message(limits))
        self.refusal = refusal


def check_pieces(pieces, scale: float = 1.0, volume=None, limits: Limits | None = None) -> None:
    """Raises AcceptanceError when the vehicle would refuse `pieces` (gcs.link.upload.Piece
    list) played at `scale` in the flight volume `volume` (default: the firmware's)."""
    lim = limits or DEFAULT_LIMITS
    if volume is not None:
        lim = lim.with_volume(volume)
    r = refusal(pieces, scale, lim)
    if r is not None:
        raise AcceptanceError(r, lim)


def refusal(pieces, scale: float = 1.0, limits: Limits = DEFAULT_LIMITS) -> Refusal | None:
    """Why the vehicle would refuse (None: accepted). Same order of checks as
    fc_traj_check_pieces: structure, then piece by piece."""
    scale32 = float(_F32(scale))
    ps = [(int(p.type), float(_F32(p.duration)), np.asarray(p.coeffs, dtype=_F32).astype(float).reshape(4, 8))
          for p in pieces]
    r = _check_structure(ps, scale32)
    if r is not None:
        return r
    q16 = max(1, int(_F32(_F32(scale32) * _F32(65536.0) + _F32(0.5))))
    run = _HoldRun(limits)
    if ps[0][0] == HOLD:
        first = np.zeros((4, 5))
        first[:, 0] = ps[0][2][:, 0]
    else:
        first = np.zeros((4, 5))
        first[:, 0] = _piece_derivs(ps[0], 0.0)[:, 0]
    run.reset(first, 0)
    tau = 0
    for i, p in enumerate(ps):
        tau_end = tau + _duration_us(p[1])
        start, end = _played_us(tau, q16), _played_us(tau_end, q16)
        if p[0] == HOLD:
            r = run.hold(p, i, start, end, i + 1 == len(ps), scale32)
        else:
            r = _check_smooth_piece(limits, p, i, start * 1e-6, scale32)
            e = _piece_derivs(p, p[1])
            e = e * np.array([1.0, scale32, scale32**2, scale32**3, scale32**4])
            e[3, 3:] = 0.0
            run.reset(e, end)
        if r is not None:
            return r
        tau = tau_end
    return None


def _duration_us(d: float) -> int:
    return int(_F32(_F32(d) * _F32(1.0e6)) + _F32(0.5))


def _played_us(tau_us: int, q16: int) -> int:
    return (tau_us * 65536 + q16 - 1) // q16


def _check_structure(ps, scale: float) -> Refusal | None:
    if not ps or len(ps) > CAPACITY:
        return Refusal("bounds", -1, len(ps), CAPACITY, 0.0, scale,
                       detail=f"{len(ps)} pieces: the vehicle holds 1..{CAPACITY}")
    if not math.isfinite(scale) or not 0.0 < scale <= SCALE_MAX:
        return Refusal("scale", -1, scale, SCALE_MAX, 0.0, scale,
                       detail=f"time scale {scale:g} outside (0, {SCALE_MAX:g}]")
    total = 0
    for i, (typ, d, c) in enumerate(ps):
        bad = None
        if typ not in (POLY7, BEZIER3, SINUSOID, HOLD):
            bad = f"unknown piece type {typ}"
        elif not math.isfinite(d) or not 1e-6 <= d <= PIECE_MAX_DURATION:
            bad = f"duration {d:g} s outside [1e-06, {PIECE_MAX_DURATION:g}] s"
        elif not np.all(np.isfinite(c)):
            a, k = np.argwhere(~np.isfinite(c))[0]
            bad = f"coefficient {k} of {'x y z yaw'.split()[a]} is {c[a, k]}"
        if bad:
            return Refusal("piece", i, d, PIECE_MAX_DURATION, total * 1e-6 / scale, scale, detail=bad)
        du = _duration_us(d)
        if du == 0 or du > MAX_TOTAL_US - total:
            return Refusal("total_time", i, (total + du) * 1e-6, MAX_TOTAL_US * 1e-6,
                           total * 1e-6 / scale, scale)
        total += du
    return None


# ---- polynomial and sinusoid pieces ----

_FACT = np.array([math.factorial(j) for j in range(9)], dtype=float)


def _power_basis(typ: int, d: float, c: np.ndarray) -> np.ndarray:
    if typ == POLY7:
        return c
    b = c[:, :4]
    out = np.zeros((4, 8))
    out[:, 0] = b[:, 0]
    out[:, 1] = 3 * (b[:, 1] - b[:, 0]) / d
    out[:, 2] = 3 * (b[:, 0] - 2 * b[:, 1] + b[:, 2]) / d**2
    out[:, 3] = (b[:, 3] - 3 * b[:, 2] + 3 * b[:, 1] - b[:, 0]) / d**3
    return out


def _poly_derivs(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(4, 8, N): derivatives 0..7 of each axis at times t."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.zeros((4, 8, t.size))
    for a in range(4):
        p = np.polynomial.Polynomial(c[a])
        for d in range(8):
            out[a, d] = p.deriv(d)(t) if d else p(t)
    return out


def _sinusoid_derivs(c: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(4, 8, N): derivatives 0..7 of (A + B t) sin(w (t0 + t) + phi) + C, (3.44)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    out = np.zeros((4, 8, t.size))
    for a in range(4):
        A, B, C, t0, w, phi = c[a, :6]
        th = w * (t0 + t) + phi
        g = A + B * t
        for n in range(8):
            v = g * w**n * np.sin(th + n * np.pi / 2)
            if n:
                v = v + n * B * w ** (n - 1) * np.sin(th + (n - 1) * np.pi / 2)
            out[a, n] = v
        out[a, 0] += C
    return out


def _piece_derivs(p, t: float) -> np.ndarray:
    """(4, 5): derivatives 0..4 of x, y, z, yaw at local time t (HOLD: the point)."""
    typ, d, c = p
    if typ == HOLD:
        out = np.zeros((4, 5))
        out[:, 0] = c[:, 0]
        return out
    if typ == SINUSOID:
        return _sinusoid_derivs(c, [t])[:, :5, 0]
    return _poly_derivs(_power_basis(typ, d, c), [t])[:, :5, 0]


def _check_smooth_piece(lim: Limits, p, index: int, t0: float, scale: float) -> Refusal | None:
    typ, T, c = p
    n = INTERVALS
    dt = 0.5 * T / n
    tm = T * (np.arange(n) + 0.5) / n
    if typ == SINUSOID:
        d = _sinusoid_derivs(c, tm)
        g = np.maximum(np.abs(c[:, 0]), np.abs(c[:, 0] + c[:, 1] * T))
        w = np.abs(c[:, 4])
        m8 = g * w**8 + 8 * np.abs(c[:, 1]) * w**7
    else:
        d = _poly_derivs(_power_basis(typ, T, c), tm)
        m8 = np.zeros(4)
    with np.errstate(over="ignore", invalid="ignore"):
        dtp = dt ** np.arange(9)
        ad = np.abs(d)  # (4, 8, n)
        radius = m8[:, None] * dtp[8] / _FACT[8] + np.einsum("ajn,j->an", ad[:, 1:], dtp[1:8] / _FACT[1:8])
        der = np.zeros((4, 5, n))
        for k in range(1, 5):
            j = np.arange(k, 8)
            der[:, k] = (m8[:, None] * dtp[8 - k] / _FACT[8 - k]
                         + np.einsum("ajn,j->an", ad[:, j], dtp[j - k] / _FACT[j - k])) * scale**k
        der[3, 3:] = 0.0
    return _first_refusal(lim, d[:, 0], radius, der, index, t0 + tm / scale, scale, d[:3, 2] * scale**2)


def _thrust_bound(der, acc):
    """The thrust rule: a bound of |a + g e_z| over each span, per axis the expansion
    point's |a + g e_z| plus the Taylor remainder der - |a| (fc_accept.c thrust_bound).
    It replaced |a| <= 10 m/s^2, which no flip can meet (upside down |a| = g + T/m with
    T >= T_min): facts.toml [acceptance]."""
    shift = np.array([0.0, 0.0, GRAVITY])[:, None]
    v = der[:3, 2] - np.abs(acc) + np.abs(acc + shift)
    return np.sqrt(np.sum(v * v, axis=0))


def _first_refusal(lim: Limits, centre, radius, der, index, times, scale, acc=None) -> Refusal | None:
    """centre, radius (4, n); der (4, 5, n); times (n,); acc (3, n) the signed
    acceleration at each expansion point (0: a point at rest). The first span (then the
    first rule, in fc_accept.c's order) that fails."""
    if acc is None:
        acc = np.zeros((3, der.shape[2]))
    with np.errstate(over="ignore", invalid="ignore"):
        checks = []  # (rule, axis, value (n,), limit, failed (n,))
        for a in range(4):
            v = centre[a] + radius[a]
            checks.append(("nonfinite", a, v, 0.0, ~(np.isfinite(centre[a]) & np.isfinite(radius[a]))))
            for k in range(1, 5):
                checks.append(("nonfinite", a, der[a, k], 0.0, ~np.isfinite(der[a, k])))
        for a in range(3):
            low, high = centre[a] - radius[a], centre[a] + radius[a]
            checks.append(("volume", a, low, lim.volume_min[a], ~(low >= lim.volume_min[a])))
            checks.append(("volume", a, high, lim.volume_max[a], ~(high <= lim.volume_max[a])))
        for k, rule, L in ((1, "speed", lim.speed), (2, "acceleration", lim.acceleration),
                           (3, "jerk", lim.jerk), (4, "snap", lim.snap)):
            v = _thrust_bound(der, acc) if k == 2 else np.sqrt(der[0, k] ** 2 + der[1, k] ** 2 + der[2, k] ** 2)
            checks.append((rule, 0, v, L, ~(v <= L)))
        yaw = np.abs(centre[3]) + radius[3]
        checks.append(("yaw", 3, yaw, lim.yaw, ~(yaw <= lim.yaw)))
        checks.append(("yaw_rate", 3, der[3, 1], lim.yaw_rate, ~(der[3, 1] <= lim.yaw_rate)))
        checks.append(("yaw_acceleration", 3, der[3, 2], lim.yaw_acceleration,
                       ~(der[3, 2] <= lim.yaw_acceleration)))
    failed = np.array([c[4] for c in checks])  # (rules, n)
    spans = np.flatnonzero(failed.any(axis=0))
    if spans.size == 0:
        return None
    s = spans[0]
    rule, axis, value, limit, _ = checks[int(np.flatnonzero(failed[:, s])[0])]
    return Refusal(rule, index, float(value[s]), float(limit), float(times[s]), scale, axis)


# ---- HOLD pieces through the smoothing filter (3.39)-(3.40) ----

_BINOM5 = np.array([1.0, 5.0, 10.0, 10.0, 5.0])


class _HoldRun:
    """The filter of fc_smooth.c in the scaled state z_i = y^(i) / a^i, Tustin."""

    def __init__(self, lim: Limits):
        self.lim = lim
        a, h = lim.smooth_a, lim.smooth_h
        self.a, self.h = a, h
        self.h_us = int(_F32(_F32(h) * _F32(1e6)) + _F32(0.5))
        Ah = np.zeros((5, 5))
        Ah[np.arange(4), np.arange(1, 5)] = a * h / 2
        Ah[4] = -a * h / 2 * _BINOM5
        M, P = np.eye(5) - Ah, np.eye(5) + Ah
        self.Ad = np.linalg.solve(M, P)
        self.Bd = np.linalg.solve(M, np.eye(5)[:, 4] * (a * h / 2))
        self.x = np.zeros((4, 5))
        self.u_prev = np.zeros(4)
        self.grid_us = 0

    def reset(self, sp: np.ndarray, t_us: int) -> None:
        """sp (4, 5): x, y, z, yaw with derivatives 0..4 (yaw: 0..2)."""
        self.x = sp / self.a ** np.arange(5)
        self.x[3, 3:] = 0.0
        self.u_prev = sp[:, 0].copy()
        self.grid_us = t_us

    def _span(self, u, index, t_us, scale) -> Refusal | None:
        z = np.concatenate([self.x, (u - self.x @ _BINOM5)[:, None]], axis=1)  # (4, 6)
        ah = self.a * self.h
        with np.errstate(over="ignore", invalid="ignore"):
            bound = np.zeros((4, 5))
            for i in range(5):
                j = np.arange(i, 6)
                bound[:, i] = np.abs(z[:, j]) @ (ah ** (j - i) / _FACT[j - i])
            der = (bound * self.a ** np.arange(5))[:, :, None]
            radius = (bound[:, 0] - np.abs(z[:, 0]))[:, None]
        return _first_refusal(self.lim, z[:, :1], radius, der, index, np.array([t_us * 1e-6]), scale,
                              z[:3, 2:3] * self.a**2)

    def hold(self, p, index, start_us, end_us, last, scale) -> Refusal | None:
        u = p[2][:, 0].copy()
        pt = _first_refusal(self.lim, u[:, None], np.zeros((4, 1)), np.zeros((4, 5, 1)), index,
                            np.array([start_us * 1e-6]), scale)
        if pt is not None:
            return pt
        h = self.h_us
        first = self.grid_us + h
        if start_us > self.grid_us:
            first = self.grid_us + h * ((start_us - self.grid_us + h - 1) // h)
        steps = (end_us - first + h - 1) // h if end_us > first else 0
        if last:
            steps = SETTLE_STEPS
        r = self._span(u, index, start_us, scale)
        if r is not None:
            return r
        for k in range(min(steps, SETTLE_STEPS)):
            self.x = self.x @ self.Ad.T + np.outer(self.u_prev + u, self.Bd)
            self.u_prev = u
            r = self._span(u, index, first + k * h, scale)
            if r is not None:
                return r
        if steps > SETTLE_STEPS:
            self.x = np.zeros((4, 5))
            self.x[:, 0] = u
            self.u_prev = u
        if steps > 0:
            self.grid_us = first + (steps - 1) * h
        return None
