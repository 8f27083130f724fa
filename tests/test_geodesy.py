"""autopilot/geodesy.py against an independent implementation (pymap3d, pure Python): the local
tangent-plane frame at 1 and 5 km in 8 directions, the round trip, and how far that frame is from
geodesic distance and azimuth (Vincenty). The docstring's accuracy figures come from here."""

import math

import pymap3d
import pytest
from pymap3d.vincenty import vdist, vreckon

from autopilot.geodesy import GeoOrigin

ORIGINS = [GeoOrigin(59.4370, 10.4790), GeoOrigin(-35.3632, 149.1652), GeoOrigin(0.0, 0.0),
           GeoOrigin(80.0, 179.99)]
RANGES_M = [1000.0, 5000.0]
AZIMUTHS_DEG = [45.0 * k for k in range(8)]
CASES = [(o, s, az) for o in ORIGINS for s in RANGES_M for az in AZIMUTHS_DEG]


def _ids(case):
    o, s, az = case
    return f"{o.lat_deg:g},{o.lon_deg:g}-{s / 1000:g}km-{az:g}deg"


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_local_frame_is_the_tangent_plane_to_a_micrometre(case):
    o, s, az = case
    lat, lon = vreckon(o.lat_deg, o.lon_deg, s, az)  # a surface point s metres away at azimuth az
    n_ref, e_ref, _ = pymap3d.geodetic2ned(lat, lon, 0.0, o.lat_deg, o.lon_deg, 0.0)
    x, y = o.to_local(lat, lon)
    assert math.hypot(x - n_ref, y - e_ref) < 1e-6
    lat2, lon2 = o.to_geodetic(n_ref, e_ref)
    miss_m, _ = vdist(lat, lon, lat2, lon2)
    assert miss_m < 1e-6, f"to_geodetic misses the point by {miss_m} m"


@pytest.mark.parametrize("case", CASES, ids=[_ids(c) for c in CASES])
def test_local_frame_against_geodesic_distance_and_azimuth(case):
    """The tangent plane is not the azimuthal-equidistant frame: they differ by ~s^3/(6 R^2),
    which stays well under a centimetre at 5 km (the issue's bar: 1 cm at 5 km)."""
    o, s, az = case
    lat, lon = o.to_geodetic(s * math.cos(math.radians(az)), s * math.sin(math.radians(az)))
    dist_m, az_deg = vdist(o.lat_deg, o.lon_deg, lat, lon)
    assert abs(dist_m - s) < 1e-3 * (s / 5000.0) ** 3 + 1e-6, dist_m - s
    assert abs(math.remainder(az_deg - az, 360.0)) * math.pi / 180.0 * s < 1e-3, "sideways miss under 1 mm"


def test_round_trip_is_exact_over_a_formation_area():
    o = ORIGINS[0]
    for x, y in [(0.0, 0.0), (0.5, -0.25), (123.4, -567.8), (-2500.0, 2500.0), (4999.0, -3.0)]:
        xx, yy = o.to_local(*o.to_geodetic(x, y))
        assert abs(xx - x) < 1e-6 and abs(yy - y) < 1e-6, (x, y, xx, yy)


@pytest.mark.parametrize("origin", ORIGINS, ids=lambda o: f"{o.lat_deg:g},{o.lon_deg:g}")
def test_many_points_at_once_give_each_point_the_bits_of_one(origin):
    """to_geodetic_many (numpy from MANY_MIN_POINTS points on) against to_geodetic point by point:
    bit-equal, so a vessel's published lat/lon do not depend on how many vessels the plant has."""
    import numpy as np

    from autopilot.geodesy import MANY_MIN_POINTS

    rng = np.random.default_rng(11)
    for n in (1, MANY_MIN_POINTS - 1, MANY_MIN_POINTS, 1000):
        x, y = rng.uniform(-10_000.0, 10_000.0, n).tolist(), rng.uniform(-10_000.0, 10_000.0, n).tolist()
        lat, lon = origin.to_geodetic_many(x, y)
        one = [origin.to_geodetic(a, b) for a, b in zip(x, y)]
        assert lat == [p[0] for p in one] and lon == [p[1] for p in one], n
        assert all(type(v) is float for v in lat + lon)
