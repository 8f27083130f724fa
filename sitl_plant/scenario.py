"""Scenario files: TOML in which every number is explicit.

A scenario names the hull, the leader's path and speed, each follower's initial state and slot,
every controller parameter, the disturbance, the physics step, the control rate and the duration.
Nothing has a hidden default: a missing key is an error that names it, so is an unknown one.

``[presets.<name>]`` tables hold overrides (same layout as the file) applied on request, e.g.
``--preset practical``. ``--set key=value`` overrides any field afterwards; followers are
addressed by id: ``--set followers.2.x_m=3``.

The paper's scenarios ship in ``sitl_plant/scenarios/`` and are resolvable by name.
"""

from __future__ import annotations

import copy
import functools
import math
import pickle
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from autopilot.control.geometry import Geometry, VesselState
from autopilot.control.params import PARAM_TABLE, ControllerParams, ParamError

from sitl_plant.physics.environment import SCHEMA as ENV_SCHEMA
from sitl_plant.physics.environment import VesselGeometry, build_loads
from sitl_plant.physics.environment import validate as validate_environment
from sitl_plant.physics.hull import HULL_PRESETS, HullParams
from sitl_plant.impairments import ImpairmentError, Impairments
from sitl_plant.impairments import parse as parse_impairments
from sitl_plant.verdict import VerdictBounds, VerdictError
from autopilot.paths import Circle, StraightLine, Waypoints


class ScenarioError(ValueError):
    """A scenario file or override is malformed; the message names the field."""


# Required keys and their kinds, per section. "num" = finite int/float.
_SCHEMA: dict[str, dict[str, str]] = {
    "": {"name": "str", "description": "str", "duration_s": "num"},
    "vessel": {"preset": "str", "length_m": "num", "beam_m": "num", "draft_m": "num",
               "frontal_area_m2": "num", "lateral_area_m2": "num"},
    "physics": {"step_s": "num"},
    "control": {"rate_hz": "num"},
    "disturbance": {"model": "str", "amplitude_n": "num"},
    "plant": {"state_rate_hz": "num", "cmd_timeout_s": "num", "lockstep_timeout_s": "num",
              "origin_lat_deg": "num", "origin_lon_deg": "num"},
    "leader": {"id": "int", "path": "str", "x_m": "num", "y_m": "num", "psi_rad": "num", "speed_ms": "num"},
}
_LEADER_PATH_KEYS = {"line": set(), "circle": {"radius_m", "turn"}, "waypoints": {"points", "turn_radius_m"}}
_FOLLOWER_KEYS = {"id": "int", "x_m": "num", "y_m": "num", "psi_rad": "num", "u_ms": "num", "v_ms": "num",
                  "r_rads": "num", "dist_m": "num", "angle_rad": "num"}


@dataclass(frozen=True)
class FollowerSpec:
    vessel_id: int
    initial: VesselState
    geometry: Geometry


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    duration_s: float
    hull_preset: str
    hull: HullParams
    physics_step_s: float
    control_rate_hz: float
    disturbance_model: str
    disturbance_amplitude_n: float
    geometry: VesselGeometry
    environment: dict  # waves / wind / current tables (paper disturbance from [disturbance])
    leader_id: int
    leader_path: Any  # StraightLine | Circle | Waypoints
    followers: tuple[FollowerSpec, ...]
    controller: ControllerParams
    plant: dict  # [plant] section: state rate, command timeout, lockstep timeout, geodetic origin
    verdict: VerdictBounds  # [verdict] section: what counts as diverged, implausible, converged
    impairments: Impairments  # [impairments.*]: sensing, leader link, thrusters, model mismatch
    raw: dict  # the fully resolved document (for logs and reports)

    @property
    def control_period_s(self) -> float:
        return 1.0 / self.control_rate_hz

    @property
    def physics_per_tick(self) -> int:
        return int(round(self.control_period_s / self.physics_step_s))

    def environment_config(self) -> dict:
        cfg = {"paper": {"enabled": self.disturbance_model == "paper", "amplitude_n": self.disturbance_amplitude_n}}
        cfg.update(self.environment)
        return cfg

    def follower_controller(self) -> ControllerParams:
        """The followers' controller parameters: [controller], with the hull coefficients scaled by
        [impairments.model] when it is enabled (the plant keeps the true hull)."""
        mm = self.impairments.model
        if not mm.enabled:
            return self.controller
        p = self.controller
        return p.replace(mdl_m11=p.mdl_m11 * mm.m11, mdl_m22=p.mdl_m22 * mm.m22, mdl_m33=p.mdl_m33 * mm.m33,
                         mdl_d11=p.mdl_d11 * mm.d11, mdl_d22=p.mdl_d22 * mm.d22, mdl_d33=p.mdl_d33 * mm.d33)

    def loads(self):
        """The sum of the configured environmental loads, ``loads(t_s, x) -> (N, 3)`` body frame."""
        return build_loads(self.environment_config(), self.hull, self.geometry, len(self.followers))


def builtin_names() -> list[str]:
    folder = resources.files("sitl_plant") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def load_document(name_or_path: str | Path) -> dict:
    """Read a scenario TOML by built-in name or file path."""
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.is_file():
            raise ScenarioError(f"scenario file not found: {p}")
        text = p.read_text()
    else:
        res = resources.files("sitl_plant") / "scenarios" / f"{name_or_path}.toml"
        if not res.is_file():
            raise ScenarioError(f"unknown scenario {name_or_path!r}; built-in: {', '.join(builtin_names())}")
        text = res.read_text()
    try:
        return pickle.loads(_parsed(text))  # a fresh copy each call: callers edit the document
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{name_or_path}: TOML syntax error: {exc}") from None


@functools.lru_cache(maxsize=32)
def _parsed(text: str) -> bytes:
    """The parsed document, pickled: a batch study resolves one file thousands of times, and
    parsing the TOML was 70 % of resolve() (8 ms -> 2 ms per scenario)."""
    return pickle.dumps(tomllib.loads(text), protocol=pickle.HIGHEST_PROTOCOL)


def _merge(base: dict, over: dict, where: str = "") -> None:
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            _merge(base[k], v, f"{where}{k}.")
        else:
            base[k] = copy.deepcopy(v)


def _parse_value(text: str) -> Any:
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text  # bare word, e.g. controller.virtual=backstepping


def apply_set(doc: dict, assignment: str) -> None:
    """Apply one ``key=value`` override in place. Keys must already exist."""
    if "=" not in assignment:
        raise ScenarioError(f"--set expects key=value, got {assignment!r}")
    key, text = assignment.split("=", 1)
    parts = key.strip().split(".")
    value = _parse_value(text.strip())
    node: Any = doc
    for i, part in enumerate(parts[:-1]):
        if part == "followers" and isinstance(node.get("followers"), list) and i + 1 < len(parts):
            node = node["followers"]
            continue
        if isinstance(node, list):  # followers addressed by id
            match = [f for f in node if str(f.get("id")) == part]
            if not match:
                raise ScenarioError(f"--set {key}: no follower with id {part}")
            node = match[0]
            continue
        if part not in node or not isinstance(node[part], dict):
            raise ScenarioError(f"--set {key}: unknown section {'.'.join(parts[: i + 1])!r}")
        node = node[part]
    last = parts[-1]
    if isinstance(node, dict) and last not in node:
        raise ScenarioError(f"--set {key}: unknown field {last!r}")
    node[last] = value


def resolve(name_or_path: str | Path, preset: str | None = None, sets: list[str] | tuple = ()) -> Scenario:
    doc = load_document(name_or_path)
    presets = doc.pop("presets", {})
    if preset is not None:
        if preset not in presets:
            raise ScenarioError(f"scenario has no preset {preset!r}; it has: {', '.join(sorted(presets)) or 'none'}")
        _merge(doc, presets[preset])
        doc["preset"] = preset
    for s in sets:
        apply_set(doc, s)
    return build(doc)


def _check(section: dict, schema: dict[str, str], where: str, extra: set[str] = frozenset()) -> None:
    missing = [k for k in schema if k not in section]
    if missing:
        raise ScenarioError(f"{where}: missing field(s) {', '.join(missing)}")
    unknown = [k for k in section if k not in schema and k not in extra and not isinstance(section[k], dict)]
    if unknown:
        raise ScenarioError(f"{where}: unknown field(s) {', '.join(unknown)}")
    for k, kind in schema.items():
        v = section[k]
        if kind == "str" and not isinstance(v, str):
            raise ScenarioError(f"{where}.{k}: expected a string, got {v!r}")
        if kind in ("num", "int"):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ScenarioError(f"{where}.{k}: expected a finite number, got {v!r}")
            if kind == "int" and not float(v).is_integer():
                raise ScenarioError(f"{where}.{k}: expected an integer, got {v!r}")


def build(doc: dict) -> Scenario:
    raw = copy.deepcopy(doc)
    top = {k: v for k, v in doc.items() if not isinstance(v, (dict, list))}
    _check(top, _SCHEMA[""], "scenario", extra={"preset"})
    for section in ("vessel", "physics", "control", "disturbance", "plant", "leader", "verdict"):
        if not isinstance(doc.get(section), dict):
            raise ScenarioError(f"scenario: missing section [{section}]")
    for section in ("vessel", "physics", "control", "disturbance", "plant"):
        _check(doc[section], _SCHEMA[section], section)
    _check_plant(doc["plant"])
    lead = doc["leader"]
    path_kind = lead.get("path")
    if path_kind not in _LEADER_PATH_KEYS:
        raise ScenarioError(f"leader.path: {path_kind!r} is not one of {', '.join(_LEADER_PATH_KEYS)}")
    _check(lead, _SCHEMA["leader"] | {k: "any" for k in _LEADER_PATH_KEYS[path_kind]}, "leader")
    if doc["duration_s"] <= 0:
        raise ScenarioError("duration_s: must be > 0")
    hp = doc["vessel"]["preset"]
    if hp not in HULL_PRESETS:
        raise ScenarioError(f"vessel.preset: {hp!r} is not one of {', '.join(HULL_PRESETS)}")
    step, rate = _timing(doc)
    model = doc["disturbance"]["model"]
    if model not in ("paper", "none"):
        raise ScenarioError(f"disturbance.model: {model!r} is not one of paper, none")
    geometry = _vessel_geometry(doc["vessel"])
    env = _environment(doc, step)
    path = _leader_path(lead, path_kind)
    followers = _followers(doc.get("followers"), int(lead["id"]))
    params = _controller(doc.get("controller"))
    try:
        bounds = VerdictBounds.from_table(doc["verdict"])
        impairments = parse_impairments(doc.get("impairments"))
    except (VerdictError, ImpairmentError) as exc:
        raise ScenarioError(str(exc)) from None
    return Scenario(
        name=str(doc["name"]), description=str(doc["description"]), duration_s=float(doc["duration_s"]),
        hull_preset=hp, hull=HULL_PRESETS[hp], physics_step_s=step, control_rate_hz=rate,
        disturbance_model=model, disturbance_amplitude_n=float(doc["disturbance"]["amplitude_n"]),
        geometry=geometry, environment={k: dict(v) for k, v in env.items()},
        leader_id=int(lead["id"]), leader_path=path, followers=followers, controller=params,
        plant={k: float(v) for k, v in doc["plant"].items()}, verdict=bounds, impairments=impairments, raw=raw,
    )


def _check_plant(pl: dict) -> None:
    for k in ("state_rate_hz", "cmd_timeout_s", "lockstep_timeout_s"):
        if pl[k] <= 0:
            raise ScenarioError(f"plant.{k}: must be > 0")
    if not (-89 <= pl["origin_lat_deg"] <= 89) or not (-180 <= pl["origin_lon_deg"] <= 180):
        raise ScenarioError("plant.origin_lat_deg/origin_lon_deg: out of range")


def _timing(doc: dict) -> tuple[float, float]:
    """(physics step, control rate); the control period must be a whole number of physics steps."""
    step = float(doc["physics"]["step_s"])
    rate = float(doc["control"]["rate_hz"])
    if not (0 < step <= 0.1):
        raise ScenarioError(f"physics.step_s: {step} outside (0, 0.1] s")
    if not (0 < rate <= 10000):
        raise ScenarioError(f"control.rate_hz: {rate} outside (0, 10000] Hz")
    n = (1.0 / rate) / step
    if abs(n - round(n)) > 1e-6 or round(n) < 1:
        raise ScenarioError(
            f"control.rate_hz: the control period 1/{rate:g} s must be a whole multiple of physics.step_s = {step:g} s"
        )
    return step, rate


def _vessel_geometry(v: dict) -> VesselGeometry:
    for k in ("length_m", "beam_m", "draft_m", "frontal_area_m2", "lateral_area_m2"):
        if not v[k] > 0:
            raise ScenarioError(f"vessel.{k}: must be > 0")
    return VesselGeometry(float(v["length_m"]), float(v["beam_m"]), float(v["frontal_area_m2"]),
                          float(v["lateral_area_m2"]), float(v["draft_m"]))


def _environment(doc: dict, step_s: float) -> dict:
    env = doc.get("environment")
    if not isinstance(env, dict):
        raise ScenarioError("scenario: missing section [environment] (tables waves, wind, current)")
    for sec in env:
        if sec not in ("waves", "wind", "current"):
            raise ScenarioError(f"environment.{sec}: unknown table (waves, wind, current)")
    for sec in ("waves", "wind", "current"):
        table = env.get(sec)
        if not isinstance(table, dict):
            raise ScenarioError(f"environment: missing table [environment.{sec}]")
        missing = [k for k in ENV_SCHEMA[sec] if k not in table]
        if missing:
            raise ScenarioError(f"environment.{sec}: every field must be explicit; missing {', '.join(missing)}")
    try:
        validate_environment({"paper": {"amplitude_n": float(doc["disturbance"]["amplitude_n"])}, **env})
    except ValueError as exc:
        raise ScenarioError(f"environment.{exc}") from None
    for sec in ("waves", "wind"):  # knots on physics-step boundaries (physics/environment/sampling.py)
        rate = float(env[sec]["load_rate_hz"])
        n = (1.0 / rate) / step_s if rate > 0 else 1.0
        if abs(n - round(n)) > 1e-6 or round(n) < 1:
            raise ScenarioError(f"environment.{sec}.load_rate_hz: 1/{rate:g} s must be a whole multiple of "
                                f"physics.step_s = {step_s:g} s (or 0: every call)")
    return env


def _leader_path(lead: dict, path_kind: str):
    speed = float(lead["speed_ms"])
    if speed < 0:
        raise ScenarioError("leader.speed_ms: must be >= 0")
    if path_kind == "line":
        return StraightLine(float(lead["x_m"]), float(lead["y_m"]), float(lead["psi_rad"]), speed)
    if path_kind == "circle":
        if not (isinstance(lead["radius_m"], (int, float)) and lead["radius_m"] > 0):
            raise ScenarioError("leader.radius_m: must be > 0")
        if lead["turn"] not in (1, -1):
            raise ScenarioError("leader.turn: must be +1 (starboard) or -1 (port)")
        return Circle(float(lead["x_m"]), float(lead["y_m"]), float(lead["psi_rad"]), speed,
                      float(lead["radius_m"]), int(lead["turn"]))
    try:
        path = Waypoints(tuple(tuple(p) for p in lead["points"]), speed, float(lead["turn_radius_m"]))
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"leader.points: {exc}") from None
    if speed <= 0:
        raise ScenarioError("leader.speed_ms: must be > 0 for waypoints")
    return path


def _followers(fl, leader_id: int) -> tuple[FollowerSpec, ...]:
    if not isinstance(fl, list) or not fl:
        raise ScenarioError("scenario: needs at least one [[followers]] entry")
    followers = []
    ids = {leader_id}
    for i, f in enumerate(fl):
        _check(f, _FOLLOWER_KEYS, f"followers[{i}]")
        fid = int(f["id"])
        if fid in ids:
            raise ScenarioError(f"followers[{i}].id: {fid} is used twice")
        ids.add(fid)
        if f["dist_m"] < 0:
            raise ScenarioError(f"followers[{i}].dist_m: must be >= 0")
        followers.append(FollowerSpec(
            fid,
            VesselState(float(f["x_m"]), float(f["y_m"]), float(f["psi_rad"]),
                        float(f["u_ms"]), float(f["v_ms"]), float(f["r_rads"])),
            Geometry(float(f["dist_m"]), float(f["angle_rad"])),
        ))
    return tuple(followers)


def _controller(ctrl) -> ControllerParams:
    if not isinstance(ctrl, dict):
        raise ScenarioError("scenario: missing section [controller]")
    missing = [p.key for p in PARAM_TABLE if p.key not in ctrl]
    if missing:
        raise ScenarioError(f"controller: every parameter must be explicit; missing {', '.join(missing)}")
    try:
        return ControllerParams.from_mapping(ctrl)
    except ParamError as exc:
        raise ScenarioError(f"controller: {exc}") from None


def dump_toml(doc: dict) -> str:
    """Write a scenario document back as TOML (scalars, tables, arrays of tables, arrays of
    numbers/arrays); ``load_document`` of the result gives the same document."""
    import json

    def scalar(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            if math.isinf(v):
                return "inf" if v > 0 else "-inf"
            if math.isnan(v):
                return "nan"
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(scalar(x) for x in v) + "]"
        raise TypeError(f"cannot write {v!r} to TOML")

    lines: list[str] = []

    def table(prefix: str, d: dict) -> None:
        plain = {k: v for k, v in d.items() if not isinstance(v, dict) and not (isinstance(v, list) and v and isinstance(v[0], dict))}
        if prefix:
            lines.append(f"\n[{prefix}]")
        for k, v in plain.items():
            lines.append(f"{k} = {scalar(v)}")
        for k, v in d.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}" if prefix else k, v)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                for item in v:
                    lines.append(f"\n[[{prefix + '.' if prefix else ''}{k}]]")
                    for kk, vv in item.items():
                        lines.append(f"{kk} = {scalar(vv)}")

    table("", doc)
    return "\n".join(lines) + "\n"
