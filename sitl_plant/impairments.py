"""The scenario's ``[impairments.*]`` tables: what a real boat's sensing and actuation add.

Four tables, each with ``enabled`` (and a ``seed`` where it draws random numbers), every field
explicit and in the unit its name says. The in-process simulator and the plant process build the
same models from them (physics/sensing.py, physics/actuators.py, physics/radio.py), so a seeded
impaired run is the same run in both.

- ``own_state``: what the follower's autopilot is told about its own hull — GNSS position with
  white noise (σ per axis) plus a slow random-walk bias, heading, yaw-rate and velocity noise,
  all delivered ``latency_s`` late.
- ``leader_link``: the leader's GLOBAL_POSITION_INT as received — ``rate_hz`` messages per second,
  ``latency_s`` late, lost in bursts (Gilbert–Elliott: mean loss ``loss``, mean burst length
  ``burst_len`` messages).
- ``thrusters``: first-order lag (time constant) and slew-rate limits on τu and τr (0 = no limit).
- ``model``: the controller's hull coefficients (MDL_*) scaled by a factor each (the plant keeps the
  true hull): model mismatch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from sitl_plant.physics.hull import HullParams
from sitl_plant.tables import exact_fields

SCHEMA: dict[str, dict[str, str]] = {
    "own_state": {"enabled": "bool", "seed": "int", "position_sigma_m": "num", "position_walk_m_sqrt_s": "num",
                  "heading_sigma_rad": "num", "yaw_rate_sigma_rads": "num", "velocity_sigma_ms": "num",
                  "latency_s": "num"},
    "leader_link": {"enabled": "bool", "seed": "int", "rate_hz": "num", "latency_s": "num", "loss": "num",
                    "burst_len": "num"},
    "thrusters": {"enabled": "bool", "lag_u_s": "num", "lag_r_s": "num", "slew_u_n_s": "num",
                  "slew_r_nm_s": "num"},
    "model": {"enabled": "bool", "m11": "num", "m22": "num", "m33": "num", "d11": "num", "d22": "num", "d33": "num"},
}


class ImpairmentError(ValueError):
    """An [impairments.*] table is malformed; the message names the field."""


@dataclass(frozen=True)
class OwnStateNoise:
    enabled: bool
    seed: int
    position_sigma_m: float  # white, per axis (north, east)
    position_walk_m_sqrt_s: float  # random-walk bias: its std grows as this x sqrt(t)
    heading_sigma_rad: float
    yaw_rate_sigma_rads: float
    velocity_sigma_ms: float  # per body axis (u, v)
    latency_s: float


@dataclass(frozen=True)
class LeaderLinkImpairment:
    enabled: bool
    seed: int
    rate_hz: float  # leader GLOBAL_POSITION_INT rate as sent
    latency_s: float
    loss: float  # mean fraction of messages lost, [0, 1)
    burst_len: float  # mean number of consecutive losses (>= 1)


@dataclass(frozen=True)
class ThrusterModel:
    enabled: bool
    lag_u_s: float  # first-order time constant of tau_u (0: none)
    lag_r_s: float
    slew_u_n_s: float  # |d tau_u/dt| limit (0: none)
    slew_r_nm_s: float


@dataclass(frozen=True)
class ModelMismatch:
    enabled: bool
    m11: float  # factor on the controller's MDL_M11, ...
    m22: float
    m33: float
    d11: float
    d22: float
    d33: float


@dataclass(frozen=True)
class Impairments:
    own_state: OwnStateNoise
    leader_link: LeaderLinkImpairment
    thrusters: ThrusterModel
    model: ModelMismatch

    @property
    def any_enabled(self) -> bool:
        return any(t.enabled for t in (self.own_state, self.leader_link, self.thrusters, self.model))


_TYPES = {"own_state": OwnStateNoise, "leader_link": LeaderLinkImpairment, "thrusters": ThrusterModel,
          "model": ModelMismatch}


def parse(doc: dict) -> Impairments:
    """Validate the [impairments] section (every table and field explicit)."""
    if not isinstance(doc, dict):
        raise ImpairmentError("scenario: missing section [impairments] (tables own_state, leader_link, thrusters, model)")
    unknown = [k for k in doc if k not in SCHEMA]
    if unknown:
        raise ImpairmentError(f"impairments.{unknown[0]}: unknown table ({', '.join(SCHEMA)})")
    tables = {}
    for name, schema in SCHEMA.items():
        t = doc.get(name)
        if not isinstance(t, dict):
            raise ImpairmentError(f"impairments: missing table [impairments.{name}]")
        tables[name] = _table(t, schema, f"impairments.{name}")
    _ranges(tables)
    return Impairments(**{k: _TYPES[k](**v) for k, v in tables.items()})


def _table(t: dict, schema: dict[str, str], where: str) -> dict:
    exact_fields(t, schema, where, ImpairmentError)
    out = {}
    for k, kind in schema.items():
        v = t[k]
        if kind == "bool":
            if not isinstance(v, bool):
                raise ImpairmentError(f"{where}.{k}: expected true or false, got {v!r}")
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ImpairmentError(f"{where}.{k}: expected a finite number >= 0, got {v!r}")
        elif kind == "int" and not float(v).is_integer():
            raise ImpairmentError(f"{where}.{k}: expected an integer, got {v!r}")
        out[k] = v if kind == "bool" else (int(v) if kind == "int" else float(v))
    return out


def _ranges(t: dict) -> None:
    ll = t["leader_link"]
    if not 0.1 <= ll["rate_hz"] <= 100.0:
        raise ImpairmentError(f"impairments.leader_link.rate_hz: {ll['rate_hz']:g} outside [0.1, 100] Hz")
    if not ll["loss"] < 1.0:
        raise ImpairmentError(f"impairments.leader_link.loss: {ll['loss']:g} must be < 1")
    if ll["burst_len"] < 1.0:
        raise ImpairmentError(f"impairments.leader_link.burst_len: {ll['burst_len']:g} must be >= 1")
    for k in ("latency_s",):
        for tab in ("own_state", "leader_link"):
            if t[tab][k] > 5.0:
                raise ImpairmentError(f"impairments.{tab}.{k}: {t[tab][k]:g} s is beyond 5 s")
    for k in HullParams.COEFFS:
        if not 0.1 <= t["model"][k] <= 10.0:
            raise ImpairmentError(f"impairments.model.{k}: factor {t['model'][k]:g} outside [0.1, 10]")
