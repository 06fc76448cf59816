"""Exact WGS-84 conversions: geodetic (lat, lon, h) <-> ECEF <-> local ENU.

No flat-earth shortcut: a local ENU position is the ECEF difference to the origin
rotated into the origin's east/north/up axes, so it is exact at any distance (it is a
Cartesian frame tangent at the origin, not a map projection).

Formulas (written here from the textbook statements, e.g. B. Hofmann-Wellenhof et al.,
"GNSS - Global Navigation Satellite Systems", 2008, sec. 5.6 and 10.2):

- WGS-84 ellipsoid: a = 6378137 m, 1/f = 298.257223563 (NIMA TR8350.2).
- geodetic -> ECEF: N(phi) = a / sqrt(1 - e^2 sin^2 phi),
  X = (N + h) cos phi cos lam, Y = (N + h) cos phi sin lam, Z = (N (1 - e^2) + h) sin phi.
- ECEF -> geodetic: Bowring's (1976) parametric-latitude start, then fixed-point
  iterations of tan phi = (Z + e^2 N sin phi) / p until the latitude stops changing
  (converges to well below a micrometre within a few steps for any point near the
  Earth); h = p cos phi + Z sin phi - a^2 / N, which is well conditioned at the poles
  and the equator alike.
- ENU axes at (phi0, lam0): e = (-sin lam, cos lam, 0),
  n = (-sin phi cos lam, -sin phi sin lam, cos phi), u = (cos phi cos lam, cos phi sin lam, sin phi).

Angles are degrees at the interface (as in QGroundControl plans and MAVLink), metres
for every length. Functions accept scalars or arrays (broadcast, last axis = x, y, z).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

A = 6378137.0  # semi-major axis, m (WGS-84)
F = 1.0 / 298.257223563  # flattening (WGS-84)
B = A * (1.0 - F)  # semi-minor axis
E2 = F * (2.0 - F)  # first eccentricity squared
EP2 = E2 / (1.0 - E2)  # second eccentricity squared


def prime_vertical_radius(lat_deg) -> np.ndarray:
    """N(phi): radius of curvature in the prime vertical, m."""
    s = np.sin(np.radians(lat_deg))
    return A / np.sqrt(1.0 - E2 * s * s)


def meridian_radius(lat_deg) -> np.ndarray:
    """M(phi): radius of curvature in the meridian, m."""
    s = np.sin(np.radians(lat_deg))
    return A * (1.0 - E2) / (1.0 - E2 * s * s) ** 1.5


def geodetic_to_ecef(lat_deg, lon_deg, h) -> np.ndarray:
    """ECEF (X, Y, Z) in metres of geodetic latitude/longitude (degrees) and
    ellipsoidal height (m). Shape (..., 3)."""
    phi = np.radians(np.asarray(lat_deg, float))
    lam = np.radians(np.asarray(lon_deg, float))
    h = np.asarray(h, float)
    sphi, cphi = np.sin(phi), np.cos(phi)
    n = A / np.sqrt(1.0 - E2 * sphi * sphi)
    x = (n + h) * cphi * np.cos(lam)
    y = (n + h) * cphi * np.sin(lam)
    z = (n * (1.0 - E2) + h) * sphi
    return np.stack(np.broadcast_arrays(x, y, z), axis=-1)


def ecef_to_geodetic(xyz) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lat_deg, lon_deg, h) of ECEF points (..., 3)."""
    xyz = np.asarray(xyz, float)
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    p = np.hypot(x, y)
    lam = np.arctan2(y, x)
    # Bowring's start: parametric latitude beta from tan beta = (a Z) / (b p).
    beta = np.arctan2(A * z, B * p)
    phi = np.arctan2(z + EP2 * B * np.sin(beta) ** 3, p - E2 * A * np.cos(beta) ** 3)
    for _ in range(10):
        s = np.sin(phi)
        n = A / np.sqrt(1.0 - E2 * s * s)
        new = np.arctan2(z + E2 * n * s, p)
        done = np.all(np.abs(new - phi) < 1e-15)
        phi = new
        if done:
            break
    s, c = np.sin(phi), np.cos(phi)
    n = A / np.sqrt(1.0 - E2 * s * s)
    # h = p cos phi + Z sin phi - a^2/N (a^2/N = a sqrt(1 - e^2 sin^2 phi)).
    h = p * c + z * s - A * A / n
    return np.degrees(phi), np.degrees(lam), h


def enu_rotation(lat_deg, lon_deg) -> np.ndarray:
    """3x3 matrix whose rows are the east, north, up unit vectors (in ECEF) at a point:
    enu = R @ (ecef - ecef_origin)."""
    phi, lam = np.radians(float(lat_deg)), np.radians(float(lon_deg))
    sp, cp, sl, cl = np.sin(phi), np.cos(phi), np.sin(lam), np.cos(lam)
    return np.array(
        [
            [-sl, cl, 0.0],
            [-sp * cl, -sp * sl, cp],
            [cp * cl, cp * sl, sp],
        ]
    )


@dataclass(frozen=True)
class Origin:
    """The geodetic point where a local ENU frame has its origin (a mission's `origin`).
    `alt` is the ellipsoidal height in metres."""

    lat: float
    lon: float
    alt: float = 0.0

    def __post_init__(self):
        if not (-90.0 <= self.lat <= 90.0):
            raise ValueError(f"latitude {self.lat} is outside [-90, 90]")
        if not (-180.0 <= self.lon <= 180.0):
            raise ValueError(f"longitude {self.lon} is outside [-180, 180]")

    @property
    def ecef(self) -> np.ndarray:
        return geodetic_to_ecef(self.lat, self.lon, self.alt)

    @property
    def rotation(self) -> np.ndarray:
        return enu_rotation(self.lat, self.lon)

    def ecef_to_enu(self, xyz) -> np.ndarray:
        d = np.asarray(xyz, float) - self.ecef
        return d @ self.rotation.T

    def enu_to_ecef(self, enu) -> np.ndarray:
        return np.asarray(enu, float) @ self.rotation + self.ecef

    def to_enu(self, lat_deg, lon_deg, alt) -> np.ndarray:
        """Local ENU (m) of geodetic points. Shape (..., 3)."""
        return self.ecef_to_enu(geodetic_to_ecef(lat_deg, lon_deg, alt))

    def to_geodetic(self, enu) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lat_deg, lon_deg, alt) of local ENU points (..., 3)."""
        return ecef_to_geodetic(self.enu_to_ecef(enu))

    def as_dict(self) -> dict:
        return {"lat": self.lat, "lon": self.lon, "alt": self.alt}
