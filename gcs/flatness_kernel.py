"""The flatness map of `gcs.flatness` fused into one compiled call (numba, cached):
every quantity of (3.7)-(3.30) for one sample, its squared rotor speeds (2.11) and
its limit checks (S_Omega's range, (5.2)-(5.3)) are computed from registers before
the next sample is read, instead of ~150 whole-array NumPy passes; then one
branch-free loop over the (N, 4) squared speeds applies S_Omega, the square root and
the PWM map (4.1). The equations and their thesis notes are documented in
`gcs.flatness`; the per-sample steps below follow them in order and with the same
guards (IEEE arithmetic, no fastmath). The rotor maps are not written here: they
are `gcs.model.rotor_maps`'s functions, the ones `gcs.model.rotors` applies to whole
arrays, compiled by numba."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from gcs.flatness_flags import (A33_SINGULAR, AXIS_SINGULAR, DET_SINGULAR, FEASIBLE, FREE_FALL, RATE_BAD, RATE_ROW,
                                ROTOR_BAD, ROTOR_ROW, SINGULAR, SINGULAR_ROW, THRUST_BAD, THRUST_ROW)
from gcs.model import rotor_maps

EPS_ACC = 1e-3  # m/s^2: below this |p_ddot + g z_G| the thrust direction is undefined
EPS_AXIS = 1e-6  # |y_C x z_B| below this: x_B undefined by (3.9)
EPS_DET = 1e-6  # |cos(theta)| below this: Tait-Bryan rates undefined


@nb.njit(cache=True, inline="always", error_model="numpy")
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@nb.njit(cache=True, inline="always", error_model="numpy")
def _safe(x, eps):
    if abs(x) < eps:
        return (-eps if x < 0 else eps), True
    return x, False


@nb.njit(cache=True, error_model="numpy")
def _quaternion(R, i):
    """w >= 0 quaternion (w, x, y, z) of R[i]: sqrt(1 + tr) / 2 where the trace is >= 0,
    otherwise Shepperd's branch with the largest diagonal (as `rotation.matrix_to_quat`).
    Kept in registers until `_store_continuous` stores it once (stored and read back
    per component, the kernel took 2 % longer)."""
    r = R[i]
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    b = 0
    if tr < 0.0:
        best = tr
        for j in range(3):
            if r[j, j] > best:
                best, b = r[j, j], j + 1
    if b == 0:
        s = 2.0 * math.sqrt(max(1.0 + tr, 1e-12 if tr >= 0.0 else 1e-300))
        w, x, y, z = 0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
    elif b == 1:
        s = 2.0 * math.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 1e-300))
        w, x, y, z = (r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s
    elif b == 2:
        s = 2.0 * math.sqrt(max(1.0 + r[1, 1] - r[0, 0] - r[2, 2], 1e-300))
        w, x, y, z = (r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(max(1.0 + r[2, 2] - r[0, 0] - r[1, 1], 1e-300))
        w, x, y, z = (r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s
    if tr < 0.0:  # Shepperd's branches are normalised (as matrix_to_quat)
        nq = math.sqrt(w ** 2 + x ** 2 + y ** 2 + z ** 2)
        w, x, y, z = w / nq, x / nq, y / nq, z / nq
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    return w, x, y, z


@nb.njit(cache=True, error_model="numpy")
def _attitude(P, yaw, i, g, R):
    """(3.7)-(3.10) for sample i: R[i] (columns x_B y_B z_B), |acc|, flags, cos/sin psi."""
    a0, a1, a2 = P[2, i, 0], P[2, i, 1], P[2, i, 2] + g
    na = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    flags = 0
    if na < EPS_ACC:
        z0, z1, z2 = 0.0, 0.0, 1.0
        flags |= FREE_FALL
    else:
        z0, z1, z2 = a0 / na, a1 / na, a2 / na
    cp, sp = math.cos(yaw[0, i]), math.sin(yaw[0, i])
    v0, v1, v2 = _cross(-sp, cp, 0.0, z0, z1, z2)  # y_C x z_B
    nv = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if nv < EPS_AXIS:  # y_C || z_B: x_C is then perpendicular to z_B and continues x_B
        x0, x1, x2 = cp, sp, 0.0
        flags |= AXIS_SINGULAR
    else:
        x0, x1, x2 = v0 / nv, v1 / nv, v2 / nv
    y0, y1, y2 = _cross(z0, z1, z2, x0, x1, x2)
    R[i, 0, 0], R[i, 1, 0], R[i, 2, 0] = x0, x1, x2
    R[i, 0, 1], R[i, 1, 1], R[i, 2, 1] = y0, y1, y2
    R[i, 0, 2], R[i, 1, 2], R[i, 2, 2] = z0, z1, z2
    return na, flags, cp, sp


@nb.njit(cache=True, error_model="numpy")
def _rates(P, yaw, i, m, R, na, cp, sp, out_w, out_eta):
    """(3.12)-(3.20): body rates and Tait-Bryan rates; returns what (3.21)-(3.29) reuse."""
    x0, x1, x2 = R[i, 0, 0], R[i, 1, 0], R[i, 2, 0]
    y0, y1, y2 = R[i, 0, 1], R[i, 1, 1], R[i, 2, 1]
    z0, z1, z2 = R[i, 0, 2], R[i, 1, 2], R[i, 2, 2]
    flags = 0
    det, bad = _safe(x0 * cp + x1 * sp, EPS_DET)  # x_B . x_C = cos(theta)
    if bad:
        flags |= DET_SINGULAR
    inv_det = 1.0 / det
    r0, r1, r2 = _cross(x0, x1, x2, -sp, cp, 0.0)  # third row of M^-1 (times det)
    r0, r1, r2 = r0 * inv_det, r1 * inv_det, r2 * inv_det
    a31, a32 = r0 * x0 + r1 * x1 + r2 * x2, r0 * y0 + r1 * y1 + r2 * y2
    a33, bad = _safe(r0 * z0 + r1 * z1 + r2 * z2, EPS_DET)
    if bad:
        flags |= A33_SINGULAR
    thrust = m * na
    ts = max(thrust, m * EPS_ACC)
    j0, j1, j2 = P[3, i, 0], P[3, i, 1], P[3, i, 2]
    zj = z0 * j0 + z1 * j1 + z2 * j2
    k = m / ts
    h0, h1, h2 = k * (j0 - zj * z0), k * (j1 - zj * z1), k * (j2 - zj * z2)  # (3.14)
    inv_a33 = 1.0 / a33
    wx = -(y0 * h0 + y1 * h1 + y2 * h2)  # (3.15)
    wy = x0 * h0 + x1 * h1 + x2 * h2  # (3.16)
    wz = (yaw[1, i] - a31 * wx - a32 * wy) * inv_a33  # (3.18)
    out_w[i, 0], out_w[i, 1], out_w[i, 2] = wx, wy, wz
    g0 = x0 * wx + y0 * wy + z0 * wz  # omega in the world frame
    g1 = x1 * wx + y1 * wy + z1 * wz
    g2 = x2 * wx + y2 * wy + z2 * wz
    out_eta[i, 0] = (cp * g0 + sp * g1) * inv_det  # (3.19)-(3.20)
    out_eta[i, 1] = (x0 * g1 - x1 * g0) * inv_det
    out_eta[i, 2] = yaw[1, i]
    return flags, thrust, ts, m * zj, g0, g1, g2, r0, r1, r2, a31, a32, a33


@nb.njit(cache=True, error_model="numpy")
def _accelerations(P, yaw, i, m, R, cp, sp, thrust, ts, tdot, g0, g1, g2, r0, r1, r2, a31, a32, a33, eta, out_a):
    """(3.21)-(3.29) with the corrections of the `gcs.flatness` notes."""
    x0, x1, x2 = R[i, 0, 0], R[i, 1, 0], R[i, 2, 0]
    y0, y1, y2 = R[i, 0, 1], R[i, 1, 1], R[i, 2, 1]
    z0, z1, z2 = R[i, 0, 2], R[i, 1, 2], R[i, 2, 2]
    c0, c1, c2 = _cross(g0, g1, g2, thrust * z0, thrust * z1, thrust * z2)
    c0, c1, c2 = _cross(g0, g1, g2, c0, c1, c2)
    v0, v1, v2 = m * P[4, i, 0] - c0, m * P[4, i, 1] - c1, m * P[4, i, 2] - c2  # (3.22)
    zv = z0 * v0 + z1 * v1 + z2 * v2
    d0, d1, d2 = _cross(g0, g1, g2, z0, z1, z2)
    h0 = (v0 - zv * z0 - 2.0 * tdot * d0) / ts  # (3.24)
    h1 = (v1 - zv * z1 - 2.0 * tdot * d1) / ts
    h2 = (v2 - zv * z2 - 2.0 * tdot * d2) / ts
    ax = -(y0 * h0 + y1 * h1 + y2 * h2)  # (3.25)
    ay = x0 * h0 + x1 * h1 + x2 * h2  # (3.26)
    e0, e1 = eta[i, 0], eta[i, 1]
    o0, o1, o2 = _cross(g0, g1, g2, x0, x1, x2)
    k = e1 * yaw[1, i]
    m0, m1, m2 = e0 * o0 - k * cp, e0 * o1 - k * sp, e0 * o2  # z_G x y_C = -x_C
    b3 = -(r0 * m0 + r1 * m1 + r2 * m2)  # (3.28)
    az = (yaw[2, i] - b3 - a31 * ax - a32 * ay) / a33  # (3.29)
    out_a[i, 0], out_a[i, 1], out_a[i, 2] = ax, ay, az


@nb.njit(cache=True, error_model="numpy")
def _torque(i, w, a, inertia, tau):
    """(3.30): tau = I alpha + omega x I omega."""
    I0, I1, I2 = inertia[0], inertia[1], inertia[2]
    q0, q1, q2 = _cross(w[i, 0], w[i, 1], w[i, 2], I0 * w[i, 0], I1 * w[i, 1], I2 * w[i, 2])
    tau[i, 0], tau[i, 1], tau[i, 2] = I0 * a[i, 0] + q0, I1 * a[i, 1] + q1, I2 * a[i, 2] + q2


@nb.njit(cache=True, inline="always")
def _sample_finite(P, yaw, i):
    """No NaN or inf among sample i's flat outputs (no temporaries)."""
    s = yaw[0, i] + yaw[1, i] + yaw[2, i]
    for d in range(5):
        s += P[d, i, 0] + P[d, i, 1] + P[d, i, 2]
    if math.isfinite(s):  # a sum is finite only when no term is NaN or inf... or it overflows
        return True
    for d in range(5):
        for a in range(3):
            if not math.isfinite(P[d, i, a]):
                return False
    for d in range(3):
        if not math.isfinite(yaw[d, i]):
            return False
    return True


def _compiled(fn):
    """A `gcs.model.rotor_maps` formula as a numba function, inlined where it is called."""
    return nb.njit(cache=True, inline="always", error_model="numpy")(fn)


_squares_of_wrench = _compiled(rotor_maps.squares_of_wrench)
_square_reachable = _compiled(rotor_maps.square_reachable)
_saturate_square = _compiled(rotor_maps.saturate_square)
_duty_of_rotor_thrust = _compiled(rotor_maps.duty_of_rotor_thrust)
_thrust_bound_of_tilt = _compiled(rotor_maps.thrust_bound_of_tilt)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _squares(i, T, tau, m_inv, sq_lo, sq_hi, sq):
    """Sample i's squared rotor speeds by (2.11) inverted, into sq[i] (`_rotor_maps`
    turns them into speeds and PWM); whether every rotor is inside S_Omega's range
    (as `gcs.model.rotors.rotor_speeds`)."""
    s0, s1, s2, s3 = _squares_of_wrench(m_inv, T, tau[i, 0], tau[i, 1], tau[i, 2])
    sq[i, 0], sq[i, 1], sq[i, 2], sq[i, 3] = s0, s1, s2, s3
    return (_square_reachable(s0, sq_lo, sq_hi) & _square_reachable(s1, sq_lo, sq_hi)
            & _square_reachable(s2, sq_lo, sq_hi) & _square_reachable(s3, sq_lo, sq_hi))


@nb.njit(cache=True, error_model="numpy")
def _rotor_maps(sq, pwm, start, stop, sq_lo, sq_hi, k, c1, c2):
    """Elements start..stop of the flat (4 N) squared rotor speeds, in place: S_Omega,
    Omega = sqrt, and into pwm the duty (4.1) of the saturated k Omega^2 (as
    `gcs.model.rotors.rotor_thrust_to_duty`). A branch-free loop over contiguous
    elements, which LLVM vectorises: done per sample, rotor by rotor, its eight square
    roots and four divisions a sample took 0.58 ms for 10 000 samples, this loop
    0.12 ms (JIT, interleaved)."""
    for e in range(start, stop):
        s = _saturate_square(sq[e], sq_lo, sq_hi)
        pwm[e] = _duty_of_rotor_thrust(k * s, c1, c2)
        sq[e] = math.sqrt(s)


@nb.njit(cache=True, inline="always", error_model="numpy")
def _store_continuous(q, i, w, x, y, z, flip):
    """q[i] = (w, x, y, z) times the sign that keeps it within 90 degrees of q[i-1]
    (no q / -q jumps along the samples, as rotation.quat_continuous); that sign."""
    if i > 0:  # q[i-1] is stored flipped: the products undo it
        dq = w * q[i - 1, 0] * flip
        dq += x * q[i - 1, 1] * flip
        dq += y * q[i - 1, 2] * flip
        dq += z * q[i - 1, 3] * flip
        if dq < 0.0:
            flip = -flip
    q[i, 0], q[i, 1], q[i, 2], q[i, 3] = w * flip, x * flip, y * flip, z * flip
    return flip


@nb.njit(cache=True, inline="always", error_model="numpy")
def _store_state(i, f, state):
    """state[:, i]: feasible, and the reason rows of `gcs.flatness_flags`, from the
    sample's flag bits."""
    state[FEASIBLE, i] = f == 0
    state[SINGULAR_ROW, i] = (f & SINGULAR) != 0
    state[ROTOR_ROW, i] = (f & ROTOR_BAD) != 0
    state[THRUST_ROW, i] = (f & THRUST_BAD) != 0
    state[RATE_ROW, i] = (f & RATE_BAD) != 0


@nb.njit(cache=True, error_model="numpy")
def flat_kernel(P, yaw, m, g, inertia, max_rate, m_inv, sq_lo, sq_hi, k, c1, c2, t_min, t_max, n_inv):
    """P (5, N, 3), yaw (3, N): R (N,3,3), q (N,4) sign-continuous, omega, alpha,
    euler rates, torque (N,3), thrust, thrust rate (N,), rotor speeds and PWM (N,4),
    state (5, N) bool (rows of `gcs.flatness_flags`), and whether every input was
    finite (if not, the outputs are incomplete). Rotor maps: m_inv = M^-1 of (2.11),
    sq_lo/sq_hi = omega_min^2/omega_max^2, k, Table A.1's c1 c2; limits (5.2)-(5.3):
    t_min, t_max and n of sin^(2n). Every sample's states, then the rotor maps of all
    samples in one vectorised loop."""
    n = P.shape[1]
    R = np.empty((n, 3, 3))
    q = np.empty((n, 4))
    w, a, eta, tau = np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3))
    thrust, tdot = np.empty(n), np.empty(n)
    speed, pwm = np.empty((n, 4)), np.empty((n, 4))
    state = np.empty((5, n), np.bool_)
    flip = 1.0
    for i in range(n):
        if not _sample_finite(P, yaw, i):
            return R, q, w, a, eta, tau, thrust, tdot, speed, pwm, state, False
        na, f, cp, sp = _attitude(P, yaw, i, g, R)
        f2, T, ts, td, g0, g1, g2, r0, r1, r2, a31, a32, a33 = _rates(P, yaw, i, m, R, na, cp, sp, w, eta)
        thrust[i], tdot[i] = T, td
        _accelerations(P, yaw, i, m, R, cp, sp, T, ts, td, g0, g1, g2, r0, r1, r2, a31, a32, a33, eta, a)
        f |= f2
        _torque(i, w, a, inertia, tau)
        if w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2 > max_rate * max_rate:
            f |= RATE_BAD
        if not _squares(i, T, tau, m_inv, sq_lo, sq_hi, speed):  # S_Omega's range
            f |= ROTOR_BAD
        if not (T >= t_min and T <= _thrust_bound_of_tilt(R[i, 2, 2], t_min, t_max, n_inv)):  # (5.2)-(5.3)
            f |= THRUST_BAD
        qw, qx, qy, qz = _quaternion(R, i)
        flip = _store_continuous(q, i, qw, qx, qy, qz, flip)
        _store_state(i, f, state)
    _rotor_maps(speed.reshape(-1), pwm.reshape(-1), 0, 4 * n, sq_lo, sq_hi, k, c1, c2)
    return R, q, w, a, eta, tau, thrust, tdot, speed, pwm, state, True
