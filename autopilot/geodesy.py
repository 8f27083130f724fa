"""Local NED <-> WGS-84 geodetic, shared by the plant and the autopilot.

The local frame is the tangent plane at a geodetic origin on the ellipsoid (North, East, Down),
and a vessel is a point on the ellipsoid's surface (height 0): its local (x_n, y_e) are the
North and East components of its ECEF offset from the origin, rotated into NED (the standard
geodetic -> ECEF -> NED chain, as pymap3d's geodetic2ned with both heights 0). Down is not kept:
it is the drop of the surface below the plane, x^2/2R, 2 m at 5 km.

    to_local:    closed form (geodetic -> ECEF -> NED, take N and E)
    to_geodetic: the surface point whose N, E are the given ones: ECEF of origin + (N, E, D)
                 with D corrected once by the height found there, then ECEF -> geodetic
                 (fixed-point iteration on latitude, four steps); about 8 us, against 1.5 us
                 for the former formula

Accuracy (tests/test_geodesy.py, against pymap3d): the tangent plane to about 1e-9 m at 1 and
5 km in every direction (tested to 1e-6 m; 10 km is no different), the round trip likewise.
Against geodesic distance and azimuth from the origin (Vincenty; an azimuthal-equidistant frame
such as PX4's map projection) the tangent plane differs by about s^3 / (6 R^2): 0.004 mm at 1 km,
0.5 mm at 5 km, 4 mm at 10 km. The former equirectangular approximation (lat = lat0 + x/M,
lon = lon0 + y/(N cos lat0)) was off by 0.15 m at 1 km and 3.7 m at 5 km away from the meridian:
it ignored the convergence of the meridians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Callable

import numpy as np

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class _Ops:
    """The functions the formulas call: math's for one point, numpy's for many. On the machines
    we run on they give the same bits (tests/test_geodesy.py, as the batch engine's kernels:
    tests/test_batch.py), so a point's coordinates do not depend on how many were converted."""

    sin: Callable
    cos: Callable
    sqrt: Callable
    atan2: Callable
    degrees: Callable


_FLOAT = _Ops(math.sin, math.cos, math.sqrt, math.atan2, math.degrees)
_ARRAY = _Ops(np.sin, np.cos, np.sqrt, np.arctan2, np.degrees)
# to_geodetic_many converts fewer points than this one at a time: numpy's ~60 calls a conversion
# (~0.12 ms) cost more than the floats below it (measured crossover 20-30 points; 1 000 points:
# 0.7 ms against 5.6 ms one at a time)
MANY_MIN_POINTS = 24


def _ecef(lat_rad: float, lon_rad: float, h_m: float = 0.0) -> tuple[float, float, float]:
    s, c = math.sin(lat_rad), math.cos(lat_rad)
    n = WGS84_A_M / math.sqrt(1.0 - WGS84_E2 * s * s)  # prime-vertical radius
    return (n + h_m) * c * math.cos(lon_rad), (n + h_m) * c * math.sin(lon_rad), (n * (1.0 - WGS84_E2) + h_m) * s


def _geodetic(x, y, z, f: _Ops = _FLOAT):
    """ECEF -> (lat rad, lon rad, height m), near the surface and away from the poles (|lat| <= 89
    deg): each step shrinks the latitude error by about e^2, four give far below 1e-9 m. Floats,
    or arrays with f = _ARRAY."""
    p = f.sqrt(x * x + y * y)
    lat = f.atan2(z, p * (1.0 - WGS84_E2))
    for _ in range(4):
        s = f.sin(lat)
        n = WGS84_A_M / f.sqrt(1.0 - WGS84_E2 * s * s)
        h = p / f.cos(lat) - n
        lat = f.atan2(z, p * (1.0 - WGS84_E2 * n / (n + h)))
    s = f.sin(lat)
    n = WGS84_A_M / f.sqrt(1.0 - WGS84_E2 * s * s)
    return lat, f.atan2(y, x), p / f.cos(lat) - n


@dataclass(frozen=True)
class GeoOrigin:
    lat_deg: float
    lon_deg: float

    def __post_init__(self):
        if not (-89.0 <= self.lat_deg <= 89.0) or not (-180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"geodetic origin out of range: lat {self.lat_deg}, lon {self.lon_deg}")

    @cached_property
    def _frame(self) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
        lat, lon = math.radians(self.lat_deg), math.radians(self.lon_deg)
        return _ecef(lat, lon), (math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon))

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        """(x_n_m, y_e_m) of a surface point in the tangent plane at the origin."""
        (x0, y0, z0), (sp, cp, sl, cl) = self._frame
        x, y, z = _ecef(math.radians(lat_deg), math.radians(lon_deg))
        dx, dy, dz = x - x0, y - y0, z - z0
        return -sp * cl * dx - sp * sl * dy + cp * dz, -sl * dx + cl * dy

    def to_geodetic(self, x_n_m: float, y_e_m: float) -> tuple[float, float]:
        """(lat_deg, lon_deg) of the surface point whose tangent-plane North, East are given."""
        return self._to_geodetic(x_n_m, y_e_m, _FLOAT)

    def to_geodetic_many(self, x_n_m, y_e_m) -> tuple[list[float], list[float]]:
        """to_geodetic of every point of two equal-length sequences, as lists: the same bits,
        with numpy from MANY_MIN_POINTS points on (a plant's 1 000 vessels a state tick)."""
        if len(x_n_m) < MANY_MIN_POINTS:
            pairs = [self._to_geodetic(x, y, _FLOAT) for x, y in zip(x_n_m, y_e_m)]
            return [p[0] for p in pairs], [p[1] for p in pairs]
        lat, lon = self._to_geodetic(np.asarray(x_n_m, float), np.asarray(y_e_m, float), _ARRAY)
        return lat.tolist(), lon.tolist()

    def _to_geodetic(self, x_n_m, y_e_m, f: _Ops):
        (x0, y0, z0), (sp, cp, sl, cl) = self._frame
        d = (x_n_m * x_n_m + y_e_m * y_e_m) / (2.0 * WGS84_A_M)  # the surface's drop below the plane
        for _ in range(2):  # ECEF of (N, E, D); D corrected by the height found there (mm -> nm)
            x = x0 - sp * cl * x_n_m - sl * y_e_m - cp * cl * d
            y = y0 - sp * sl * x_n_m + cl * y_e_m - cp * sl * d
            z = z0 + cp * x_n_m - sp * d
            lat, lon, h = _geodetic(x, y, z, f)
            d = d + h
        return f.degrees(lat), f.degrees(lon)
