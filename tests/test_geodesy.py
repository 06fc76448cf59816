"""WGS-84 geodetic <-> ECEF <-> ENU (gcs.geodesy): exact, millimetre round trips."""

import numpy as np
import pytest

from gcs import geodesy as g


def test_ellipsoid_constants():
    # Derived constants of WGS-84 as tabulated in NIMA TR8350.2, table 3.3.
    assert g.B == pytest.approx(6356752.3142, abs=1e-4)
    assert g.E2 == pytest.approx(6.69437999014e-3, rel=1e-11)


@pytest.mark.parametrize(
    "lat,lon,h,xyz",
    [
        (0.0, 0.0, 0.0, (g.A, 0.0, 0.0)),
        (0.0, 90.0, 0.0, (0.0, g.A, 0.0)),
        (0.0, 180.0, 100.0, (-(g.A + 100.0), 0.0, 0.0)),
        (90.0, 0.0, 0.0, (0.0, 0.0, g.B)),
        (-90.0, 0.0, -50.0, (0.0, 0.0, -(g.B - 50.0))),
    ],
)
def test_ecef_of_special_points(lat, lon, h, xyz):
    assert np.allclose(g.geodetic_to_ecef(lat, lon, h), xyz, atol=1e-6)


def test_ecef_satisfies_the_ellipsoid_equation():
    # Points at h = 0 lie on x^2/a^2 + y^2/a^2 + z^2/b^2 = 1, and the normal there
    # (the up axis of ENU) is along the gradient of that equation.
    rng = np.random.default_rng(1)
    lat = rng.uniform(-89.9, 89.9, 200)
    lon = rng.uniform(-180, 180, 200)
    p = g.geodetic_to_ecef(lat, lon, 0.0)
    lhs = (p[:, 0] ** 2 + p[:, 1] ** 2) / g.A**2 + p[:, 2] ** 2 / g.B**2
    assert np.allclose(lhs, 1.0, atol=1e-14)
    for i in range(10):
        grad = np.array([p[i, 0] / g.A**2, p[i, 1] / g.A**2, p[i, 2] / g.B**2])
        up = g.enu_rotation(lat[i], lon[i])[2]
        assert np.allclose(up, grad / np.linalg.norm(grad), atol=1e-12)


def test_geodetic_ecef_round_trip_submillimetre_everywhere():
    rng = np.random.default_rng(2)
    lat = np.concatenate([rng.uniform(-90, 90, 2000), [90.0, -90.0, 0.0, 89.999999, -0.0000001]])
    lon = rng.uniform(-180, 180, lat.size)
    h = rng.uniform(-500.0, 40000.0, lat.size)
    lat2, lon2, h2 = g.ecef_to_geodetic(g.geodetic_to_ecef(lat, lon, h))
    # 1e-9 degree of latitude is 0.11 mm on the ground.
    assert np.max(np.abs(lat2 - lat)) < 1e-9
    away = np.abs(lat) < 89.9  # longitude is meaningless at the poles
    dlon = (lon2 - lon + 180) % 360 - 180
    assert np.max(np.abs(dlon[away])) < 1e-9
    assert np.max(np.abs(h2 - h)) < 1e-6


def test_enu_axes_are_orthonormal_and_right_handed():
    R = g.enu_rotation(47.3977, 8.5456)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.allclose(np.cross(R[0], R[1]), R[2], atol=1e-15)


def test_small_steps_match_the_radii_of_curvature():
    # Independent of the ECEF path: at height h a step dphi north is (M + h) dphi
    # metres, a step dlam east is (N + h) cos(phi) dlam metres (to first order), and a
    # step up is h metres.
    o = g.Origin(52.5200, 13.4050, 34.0)
    d = 1e-5  # degrees, about 1.1 m
    north = o.to_enu(o.lat + d, o.lon, o.alt)
    east = o.to_enu(o.lat, o.lon + d, o.alt)
    up = o.to_enu(o.lat, o.lon, o.alt + 7.0)
    M = g.meridian_radius(o.lat)
    N = g.prime_vertical_radius(o.lat)
    assert north[1] == pytest.approx((M + o.alt) * np.radians(d), abs=1e-7)
    assert abs(north[0]) < 1e-9
    assert east[0] == pytest.approx((N + o.alt) * np.cos(np.radians(o.lat)) * np.radians(d), abs=1e-7)
    assert np.allclose(up, [0, 0, 7.0], atol=1e-9)


def test_enu_is_not_a_flat_earth_projection():
    # 10 km east the ground falls below the tangent plane by about d^2 / (2 N).
    o = g.Origin(45.0, 7.0, 0.0)
    lon = o.lon + np.degrees(10000.0 / (g.prime_vertical_radius(45.0) * np.cos(np.radians(45.0))))
    p = o.to_enu(45.0, lon, 0.0)
    drop = 10000.0**2 / (2 * g.prime_vertical_radius(45.0))
    assert p[2] == pytest.approx(-drop, rel=0.01)  # ~7.8 m, which a flat-earth map would lose
    # and the parallel bends towards the pole, away from the tangent east axis:
    # by about d^2 tan(phi) / (2 N) north
    assert p[1] == pytest.approx(drop * np.tan(np.radians(45.0)), rel=0.01)


@pytest.mark.parametrize("origin", [(47.397742, 8.545594, 488.0), (-33.8688, 151.2093, 5.0), (78.22, 15.65, 10.0), (0.0, -179.9999, 0.0)])
def test_enu_geodetic_round_trip_millimetre(origin):
    o = g.Origin(*origin)
    rng = np.random.default_rng(3)
    enu = rng.uniform(-5000, 5000, (500, 3))
    enu[:, 2] = rng.uniform(-100, 300, 500)
    lat, lon, alt = o.to_geodetic(enu)
    back = o.to_enu(lat, lon, alt)
    assert np.max(np.linalg.norm(back - enu, axis=1)) < 1e-6  # a micrometre, far inside the mm
    # distances are preserved (a rigid frame, not a projection)
    ecef = g.geodetic_to_ecef(lat, lon, alt)
    assert np.allclose(np.linalg.norm(ecef - o.ecef, axis=1), np.linalg.norm(enu, axis=1), atol=1e-6)


def test_origin_rejects_bad_coordinates():
    with pytest.raises(ValueError, match="latitude"):
        g.Origin(91.0, 0.0)
    with pytest.raises(ValueError, match="longitude"):
        g.Origin(0.0, 181.0)
