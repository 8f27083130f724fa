"""Environmental load models for eq. (1): paper disturbance, irregular waves, wind, current.

Every model is a callable ``loads(t_s, x) -> (N, 3)`` giving body-frame [d_u_n, d_v_n, d_r_nm],
vectorised over the N vessels of x (N, 6) = [x_n_m, y_e_m, psi_rad, u_ms, v_ms, r_rads] (NED).
``build_loads(cfg, hull, geometry, n_vessels)`` validates a config dict and returns their sum.

Config: optional sections ``paper``, ``waves``, ``wind``, ``current``. A section that is absent, or
has ``enabled = false``, is off; a present section is on unless ``enabled = false``. Keys are
validated even in a disabled section. Directions in degrees, clockwise from north:
waves and current TOWARD which they travel/flow, wind FROM which it blows.

``waves.load_rate_hz`` and ``wind.load_rate_hz``: the rate at which those loads are evaluated
(sampling.py: knots, linear in time between them); 0 evaluates them at every call (every RK4
stage). The default, 10 Hz, keeps the wave loads of the sea-state scenario (Tp 6 s) within
0.1-0.3 % rms of every-step evaluation (measured, and as sampling.interpolation_rms predicts from
the load spectrum: tests/test_environment.py); the error scales as (wp dt)^2, so ~0.6 % at Tp 4 s
and 2.5x more at 5 Hz. It costs one evaluation per 10 physics steps instead of four per step. A scenario must also make 1 / rate
a whole number of physics steps (sitl_plant/scenario.py), so the knots fall on step boundaries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from sitl_plant.physics.hull import HullParams

from .current import Current
from .paper import NoLoads, PaperDisturbance
from .sampling import SampledLoads
from .waves import IrregularWaves, jonswap_spectrum
from .wind import Wind

__all__ = ["VesselGeometry", "build_loads", "SumLoads", "SCHEMA", "PaperDisturbance", "NoLoads",
           "IrregularWaves", "jonswap_spectrum", "Wind", "Current", "SampledLoads", "DEFAULT_LOAD_RATE_HZ"]

# waves.load_rate_hz, wind.load_rate_hz default (module docstring; README "Plant at scale")
DEFAULT_LOAD_RATE_HZ = 10.0
_LOAD_RATE_DOC = "rate the loads are evaluated at, linear in time between (sampling.py); 0 = every call"


@dataclass(frozen=True)
class VesselGeometry:
    """Hull geometry for wave and wind loads; floats or (N,) arrays for mixed fleets.

    length_m, beam_m: waterline length and beam (wave box, wind yaw lever);
    frontal_area_m2, lateral_area_m2: projected above-water areas A_F, A_L (wind);
    draft_m: draft T of the wave box (depth attenuation 1 - exp(-kT)).
    """

    length_m: float | np.ndarray
    beam_m: float | np.ndarray
    frontal_area_m2: float | np.ndarray
    lateral_area_m2: float | np.ndarray
    draft_m: float | np.ndarray = 1.0

    @classmethod
    def for_paper_hull(cls) -> "VesselGeometry":
        """Our choice for the paper's ~120 t hull (m11 = 120e3 kg); the paper gives no geometry.

        L = 32 m, B = 8 m (L/B = 4, a beamy workboat); T = 1 m, so 120 t displaced means a block
        coefficient of about 0.45; A_F = 60 m^2 (B x 7.5 m of hull + wheelhouse above water),
        A_L = 180 m^2 (L x 5.6 m mean freeboard + superstructure).
        """
        return cls(length_m=32.0, beam_m=8.0, frontal_area_m2=60.0, lateral_area_m2=180.0, draft_m=1.0)


@dataclass(frozen=True)
class Field:
    kind: str  # "bool" | "float" | "int"
    default: Any
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False  # lo excluded
    unit: str = ""
    doc: str = ""


SCHEMA: dict[str, dict[str, Field]] = {
    "paper": {
        "enabled": Field("bool", True),
        "amplitude_n": Field("float", 4e3, 0.0, unit="N", doc="A in A [sin 0.2t, 1 + 2 sin 0.3t, 2]"),
    },
    "waves": {
        "enabled": Field("bool", True),
        "hs_m": Field("float", 1.0, 0.0, 20.0, lo_open=True, unit="m", doc="significant wave height"),
        "tp_s": Field("float", 6.0, 1.0, 30.0, unit="s", doc="peak period"),
        "gamma": Field("float", 3.3, 1.0, 7.0, doc="JONSWAP peak enhancement; 1 = Pierson-Moskowitz"),
        "direction_deg": Field("float", 0.0, unit="deg", doc="mean direction waves travel TOWARD, cw from N"),
        "spreading_s": Field("float", 1.0, 0.0, 50.0, doc="s of cos^(2s) spreading"),
        "n_frequencies": Field("int", 60, 1, 2000),
        "n_directions": Field("int", 7, 1, 180, doc="1 = long-crested"),
        "seed": Field("int", 0, 0),
        "load_rate_hz": Field("float", DEFAULT_LOAD_RATE_HZ, 0.0, 1000.0, unit="Hz", doc=_LOAD_RATE_DOC),
    },
    "wind": {
        "enabled": Field("bool", True),
        "speed_ms": Field("float", 10.0, 0.0, 60.0, unit="m/s", doc="mean wind speed"),
        "direction_deg": Field("float", 0.0, unit="deg", doc="direction the wind comes FROM, cw from N"),
        "gust_std_ms": Field("float", 0.0, 0.0, 20.0, unit="m/s", doc="gust std (Harris shape); 0 = none"),
        "seed": Field("int", 0, 0),
        "cx": Field("float", 0.7, 0.0, 2.0, doc="surge coefficient"),
        "cy": Field("float", 0.8, 0.0, 2.0, doc="sway coefficient"),
        "cn": Field("float", 0.1, 0.0, 0.5, doc="yaw coefficient"),
        "load_rate_hz": Field("float", DEFAULT_LOAD_RATE_HZ, 0.0, 1000.0, unit="Hz", doc=_LOAD_RATE_DOC),
    },
    "current": {
        "enabled": Field("bool", True),
        "speed_ms": Field("float", 0.5, 0.0, 10.0, unit="m/s"),
        "direction_deg": Field("float", 0.0, unit="deg", doc="direction the current flows TOWARD, cw from N"),
        "relative_coriolis": Field("bool", False, doc="write Coriolis/added mass in relative velocity too"),
    },
}


def _check(name: str, f: Field, v: Any) -> Any:
    if f.kind == "bool":
        if not isinstance(v, bool):
            raise ValueError(f"{name}: must be true or false, got {v!r}")
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (f.kind == "int" and not isinstance(v, int)):
        raise ValueError(f"{name}: must be {'an integer' if f.kind == 'int' else 'a number'}, got {v!r}")
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v!r}")
    if f.lo is not None and (v <= f.lo if f.lo_open else v < f.lo):
        if f.hi is None:
            raise ValueError(f"{name}: must be {'>' if f.lo_open else '>='} {f.lo:g}, got {v!r}")
        raise ValueError(f"{name}: must be in {'(' if f.lo_open else '['}{f.lo:g}, {f.hi:g}], got {v!r}")
    if f.hi is not None and v > f.hi:
        raise ValueError(f"{name}: must be in {'(' if f.lo_open else '['}{f.lo:g}, {f.hi:g}], got {v!r}")
    return float(v) if f.kind == "float" else int(v)


def validate(cfg: dict) -> dict[str, dict[str, Any] | None]:
    """Complete each section with defaults; None for a section that is off. ValueError names the field."""
    if not isinstance(cfg, dict):
        raise ValueError(f"environment: must be a table/dict, got {type(cfg).__name__}")
    out: dict[str, dict[str, Any] | None] = {}
    for sec in cfg:
        if sec not in SCHEMA:
            raise ValueError(f"{sec}: unknown environment section (allowed: {', '.join(SCHEMA)})")
    for sec, fields in SCHEMA.items():
        raw = cfg.get(sec)
        if raw is None:
            out[sec] = None
            continue
        if not isinstance(raw, dict):
            raise ValueError(f"{sec}: must be a table/dict, got {raw!r}")
        for key in raw:
            if key not in fields:
                raise ValueError(f"{sec}.{key}: unknown key (allowed: {', '.join(fields)})")
        vals = {k: _check(f"{sec}.{k}", f, raw[k]) if k in raw else f.default for k, f in fields.items()}
        out[sec] = vals if vals.pop("enabled") else None
    w = out["waves"]
    if w is not None:
        steep = 2.0 * math.pi * w["hs_m"] / (9.81 * w["tp_s"] ** 2)
        if steep > 1.0 / 15.0:
            raise ValueError(f"waves.hs_m: steepness 2 pi Hs / (g Tp^2) = {steep:.3f} exceeds 1/15 (breaking) "
                             f"for waves.tp_s = {w['tp_s']:g}")
    if out["wind"] is not None and out["wind"]["gust_std_ms"] > 0.0 and out["wind"]["speed_ms"] == 0.0:
        raise ValueError("wind.gust_std_ms: must be 0 when wind.speed_ms is 0")
    return out


@dataclass(frozen=True)
class SumLoads:
    """Sum of load models; zero loads when empty. Checks x has n_vessels rows."""

    models: tuple
    n_vessels: int

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        if x.shape[0] != self.n_vessels:
            raise ValueError(f"loads: x has {x.shape[0]} rows, built for n_vessels = {self.n_vessels}")
        w = np.zeros((x.shape[0], 3))
        for m in self.models:
            w += m(t_s, x)
        return w


def _per_vessel(name: str, v: Any, n: int) -> None:
    a = np.asarray(v, float)
    if not (a.ndim == 0 or a.shape == (n,)):
        raise ValueError(f"{name}: shape {a.shape} is neither scalar nor (n_vessels,) = ({n},)")
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        raise ValueError(f"{name}: must be finite and > 0")


def build_loads(cfg: dict, hull: HullParams, geometry: VesselGeometry, n_vessels: int
                ) -> Callable[[float, np.ndarray], np.ndarray]:
    """Validated sum of the configured models (order: paper, waves, wind, current)."""
    if isinstance(n_vessels, bool) or not isinstance(n_vessels, int) or n_vessels < 1:
        raise ValueError(f"n_vessels: must be an integer >= 1, got {n_vessels!r}")
    c = validate(cfg)
    for k in HullParams.COEFFS:
        _per_vessel(f"hull.{k}", getattr(hull, k), n_vessels)
    for k in ("length_m", "beam_m", "frontal_area_m2", "lateral_area_m2", "draft_m"):
        _per_vessel(f"geometry.{k}", getattr(geometry, k), n_vessels)
    g = geometry
    models: list = []
    if c["paper"] is not None:
        models.append(PaperDisturbance(amplitude=c["paper"]["amplitude_n"]))
    if c["waves"] is not None:
        w = dict(c["waves"])
        rate = w.pop("load_rate_hz")
        models.append(_at_rate(IrregularWaves(**w, length_m=g.length_m, beam_m=g.beam_m, draft_m=g.draft_m), rate))
    if c["wind"] is not None:
        w = dict(c["wind"])
        rate = w.pop("load_rate_hz")
        models.append(_at_rate(Wind(**w, frontal_area_m2=g.frontal_area_m2, lateral_area_m2=g.lateral_area_m2,
                                    length_m=g.length_m), rate))
    if c["current"] is not None:
        models.append(Current(**c["current"], d11=hull.d11, d22=hull.d22, m11=hull.m11, m22=hull.m22))
    return SumLoads(tuple(models), n_vessels)


def _at_rate(model, rate_hz: float):
    """The model at its own rate (sampling.py), or at every call for rate 0."""
    return model if rate_hz == 0.0 else SampledLoads(model, rate_hz)
