"""Local NED <-> WGS-84 geodetic, shared by the plant and the autopilot.

Tangent-plane approximation about a geodetic origin, using the WGS-84 meridian radius M and
prime-vertical radius N at the origin latitude:

    lat = lat0 + x_n / M,       lon = lon0 + y_e / (N cos lat0)

Error below 1 cm over a few km, which is the size of a SITL formation area.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

WGS84_A_M = 6378137.0
WGS84_E2 = 6.69437999014e-3


@dataclass(frozen=True)
class GeoOrigin:
    lat_deg: float
    lon_deg: float

    def __post_init__(self):
        if not (-89.0 <= self.lat_deg <= 89.0) or not (-180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"geodetic origin out of range: lat {self.lat_deg}, lon {self.lon_deg}")

    @property
    def _radii(self) -> tuple[float, float]:
        s = math.sin(math.radians(self.lat_deg))
        w = math.sqrt(1.0 - WGS84_E2 * s * s)
        n = WGS84_A_M / w
        m = WGS84_A_M * (1.0 - WGS84_E2) / (w * w * w)
        return m, n

    def to_geodetic(self, x_n_m: float, y_e_m: float) -> tuple[float, float]:
        m, n = self._radii
        lat = self.lat_deg + math.degrees(x_n_m / m)
        lon = self.lon_deg + math.degrees(y_e_m / (n * math.cos(math.radians(self.lat_deg))))
        return lat, lon

    def to_local(self, lat_deg: float, lon_deg: float) -> tuple[float, float]:
        m, n = self._radii
        x = math.radians(lat_deg - self.lat_deg) * m
        y = math.radians(lon_deg - self.lon_deg) * n * math.cos(math.radians(self.lat_deg))
        return x, y
