"""Autopilot process configuration: one TOML file per vessel, flags override it.

    [vehicle]   sysid, role (follower | leader | virtual-leader), arm_on_start (default false)
    [mavlink]   endpoints (pymavlink strings, several), signing_key_file
    [zenoh]     endpoint the process connects to (the plant or the boat's drivers); optional
                namespace (a prefix on every key: usv-swarm -I N gives each instance its own)
    [loop]      rate_hz, pacing (realtime | lockstep), time_scale (SITL speed-up; 1 on a boat),
                rt_priority (0 = normal scheduling; 1..99: the loop thread alone asks SCHED_RR at
                that priority, see rt_sched.py)
    [paths]     log_dir (MCAP), param_file (persistent parameters), mission_file (the leader's
                mission; default mission-<sysid>.json next to param_file)
    [state]     fix_type of the state source (GPS_RAW_INT): 2d | 3d | dgps | rtk_float | rtk_fixed
    [geodesy]   origin_lat_deg, origin_lon_deg (must match the plant's / the boat's local frame)
    [params]    initial parameter values by name (FORM_DIST_M = 5.0 ...); the param file wins
    [leader]    waypoints = [[x_n_m, y_e_m], ...] for the leader role's LEAD_PATH = waypoints

``validate`` returns every problem at once, one message per field (``--check-config``), and
never raises anything else: a section that is not a table, a file that is not UTF-8, an endpoint
whose port is not 1..65535, a signing key file that cannot be read (or is empty) are each one
message, so the process never starts with what would crash it later.

arm_on_start defaults to false: a process that (re)starts, e.g. under systemd on a boat, must not
start driving by itself. With true (the SITL swarm) the vessel arms at the first tick at which
the pre-arm checks pass (prearm.py), never before.
"""

from __future__ import annotations

import enum
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autopilot.control.params import ParamError


class Role(enum.Enum):
    FOLLOWER = "follower"  # follows FOLL_SYSID's GLOBAL_POSITION_INT (a leader or another follower)
    LEADER = "leader"  # flies LEAD_PATH on its own hull and broadcasts its position
    VIRTUAL_LEADER = "virtual-leader"  # relays a kinematic vessel of the plant as a MAVLink vehicle


class Pacing(enum.Enum):
    REALTIME = "realtime"
    LOCKSTEP = "lockstep"


class FixType(enum.Enum):
    """What the state source's position is, as GPS_RAW_INT.fix_type (GPS_FIX_TYPE)."""

    FIX_2D = "2d"
    FIX_3D = "3d"
    DGPS = "dgps"
    RTK_FLOAT = "rtk_float"
    RTK_FIXED = "rtk_fixed"

    @property
    def mavlink(self) -> int:
        return {"2d": 2, "3d": 3, "dgps": 4, "rtk_float": 5, "rtk_fixed": 6}[self.value]


class ConfigError(ValueError):
    def __init__(self, problems: list[str]):
        super().__init__("; ".join(problems))
        self.problems = problems


@dataclass
class AutopilotConfig:
    sysid: int
    role: Role
    endpoints: list[str]
    zenoh_endpoint: str
    rate_hz: float
    pacing: Pacing
    log_dir: Path
    param_file: Path | None
    origin_lat_deg: float
    origin_lon_deg: float
    arm_on_start: bool = False
    time_scale: float = 1.0
    rt_priority: int = 0  # [loop] rt_priority: SCHED_RR priority of the loop thread (0: normal)
    mission_file: Path | None = None
    fix_type: FixType = FixType.FIX_3D
    signing_key_file: Path | None = None
    zenoh_namespace: str | None = None  # [zenoh] namespace: a swarm instance's key prefix (zenoh_link.py)
    params: dict[str, Any] = field(default_factory=dict)
    waypoints: list[tuple[float, float]] = field(default_factory=list)
    source: str = ""

    @property
    def signing_state_file(self) -> Path | None:
        """Where the MAVLink 2 signing timestamps persist: beside the parameter file."""
        return None if self.param_file is None else self.param_file.with_name(self.param_file.stem + ".signing.json")


_KNOWN = {
    "vehicle": {"sysid", "role", "arm_on_start"},
    "mavlink": {"endpoints", "signing_key_file"},
    "zenoh": {"endpoint", "namespace"},
    "loop": {"rate_hz", "pacing", "time_scale", "rt_priority"},
    "paths": {"log_dir", "param_file", "mission_file"},
    "state": {"fix_type"},
    "geodesy": {"origin_lat_deg", "origin_lon_deg"},
    "params": None,  # any parameter name, checked against the table
    "leader": {"waypoints"},
}
_ENDPOINT_PREFIXES = ("udpin:", "udpout:", "udp:", "tcp:", "tcpin:", "udpbcast:")


def load(path: str | Path, overrides: dict[str, Any] | None = None) -> AutopilotConfig:
    p = Path(path)
    try:
        doc = tomllib.loads(p.read_bytes().decode("utf-8"))
    except OSError as exc:
        raise ConfigError([f"{p}: cannot read ({exc.strerror})"]) from None
    except UnicodeDecodeError as exc:
        raise ConfigError([f"{p}: not UTF-8 text (byte {exc.start}: {exc.reason})"]) from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError([f"{p}: TOML syntax error: {exc}"]) from None
    for dotted, value in (overrides or {}).items():
        sec, _, key = dotted.partition(".")
        table = doc.setdefault(sec, {})
        if isinstance(table, dict):  # (a section that is not a table is reported by validate)
            table[key] = value
    return validate(doc, source=str(p), base=p.parent)


class _Fields:
    """Reads typed fields out of the document, collecting every problem instead of stopping."""

    def __init__(self, doc: dict) -> None:
        self.doc = doc
        self.problems: list[str] = []

    def get(self, sec, key, kind, default=None, required=True):
        table = self.doc.get(sec, {})
        if not isinstance(table, dict):  # reported once, by _unknown_fields
            return default
        if key not in table:
            if required:
                self.problems.append(f"{sec}.{key}: missing")
            return default
        v = table[key]
        ok = {
            "int": isinstance(v, int) and not isinstance(v, bool),
            "num": isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
            "str": isinstance(v, str),
            "bool": isinstance(v, bool),
            "list": isinstance(v, list) and all(isinstance(x, str) for x in v),
        }[kind]
        if not ok:
            self.problems.append(f"{sec}.{key}: expected {kind}, got {v!r}")
            return default
        return v

    def enum(self, sec, key, enum_t, default):
        text = self.get(sec, key, "str", default.value)
        try:
            return enum_t(text)
        except ValueError:
            self.problems.append(f"{sec}.{key}: {text!r} is not one of {', '.join(m.value for m in enum_t)}")
            return default

    def in_range(self, name, v, lo, hi, unit=""):
        if v is not None and not lo <= v <= hi:
            self.problems.append(f"{name}: {v} outside [{lo:g}, {hi:g}]{' ' + unit if unit else ''}")


def _unknown_fields(doc: dict) -> list[str]:
    out = []
    for sec, table in doc.items():
        if sec not in _KNOWN:
            out.append(f"{sec}: unknown section")
        elif not isinstance(table, dict):
            out.append(f"{sec}: expected a table ([{sec}]), got {table!r}")
        elif _KNOWN[sec] is not None:
            out += [f"{sec}.{k}: unknown field" for k in table if k not in _KNOWN[sec]]
    return out


def _host_port_ok(address: str) -> bool:
    """HOST:PORT with a non-empty host and a port 1..65535 (what the sockets will accept)."""
    host, _, port = address.rpartition(":")
    return bool(host) and port.isdigit() and 1 <= int(port) <= 65535


def _endpoint_problems(endpoints: list[str], zen: str, key_file: Path | None) -> list[str]:
    out = [f"mavlink.endpoints: {e!r} is not like udpout:HOST:PORT / udpin:HOST:PORT (port 1..65535)"
           for e in endpoints if not e.startswith(_ENDPOINT_PREFIXES) or not _host_port_ok(e.split(":", 1)[1])]
    if zen and (not zen.startswith(("tcp/", "udp/", "tls/", "quic/")) or not _host_port_ok(zen.split("/", 1)[1])):
        out.append(f"zenoh.endpoint: {zen!r} is not like tcp/127.0.0.1:7447 (port 1..65535)")
    if key_file is not None:
        try:
            if not key_file.read_bytes().strip():
                out.append(f"mavlink.signing_key_file: {key_file} is empty")
        except OSError as exc:
            out.append(f"mavlink.signing_key_file: {key_file}: cannot read ({exc.strerror})")
    return out


def _waypoints(doc: dict, problems: list[str]) -> list:
    leader = doc.get("leader", {})
    wps = leader.get("waypoints", []) if isinstance(leader, dict) else []
    if not (isinstance(wps, list) and all(isinstance(p, list) and len(p) == 2 and all(
            isinstance(c, (int, float)) and not isinstance(c, bool) and math.isfinite(c) for c in p) for p in wps)):
        problems.append("leader.waypoints: expected a list of [x_n_m, y_e_m] pairs")
        return []
    if len(wps) == 1:
        problems.append("leader.waypoints: at least two points are needed")
    return wps


def _param_problems(params: dict) -> list[str]:
    from autopilot.param_store import ParamStore

    out = []
    for name, v in params.items():
        try:
            ParamStore.spec(name).coerce(v)
        except ParamError as exc:
            out.append(f"params.{name}: {exc}")
    return out


def validate(doc: dict, source: str = "", base: Path = Path(".")) -> AutopilotConfig:
    def path_of(s):
        return None if not s else (Path(s) if Path(s).is_absolute() else base / s)

    f = _Fields(doc)
    f.problems += _unknown_fields(doc)
    sysid = f.get("vehicle", "sysid", "int", None)
    if sysid is not None and not 1 <= sysid <= 254:
        f.problems.append(f"vehicle.sysid: {sysid} outside 1..254")
    role = f.enum("vehicle", "role", Role, Role.FOLLOWER)
    arm = f.get("vehicle", "arm_on_start", "bool", False, required=False)
    endpoints = f.get("mavlink", "endpoints", "list", [])
    key_file = f.get("mavlink", "signing_key_file", "str", "", required=False)
    zen = f.get("zenoh", "endpoint", "str", "")
    namespace = f.get("zenoh", "namespace", "str", "", required=False)
    if namespace and not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", namespace):
        f.problems.append(f"zenoh.namespace: {namespace!r} is not 1..64 letters, digits, '_' or '-'")
    f.problems += _endpoint_problems(endpoints or [], zen, path_of(key_file))
    rate = f.get("loop", "rate_hz", "num", 50.0)
    f.in_range("loop.rate_hz", rate, 1.0, 1000.0, "Hz")
    scale = f.get("loop", "time_scale", "num", 1.0, required=False)
    f.in_range("loop.time_scale", scale, 0.01, 100.0)
    pacing = f.enum("loop", "pacing", Pacing, Pacing.REALTIME)
    rt_priority = f.get("loop", "rt_priority", "int", 0, required=False)
    f.in_range("loop.rt_priority", rt_priority, 0, 99)
    log_dir = f.get("paths", "log_dir", "str", "logs")
    param_file = f.get("paths", "param_file", "str", "", required=False)
    mission_file = f.get("paths", "mission_file", "str", "", required=False)
    fix = f.get("state", "fix_type", "str", FixType.FIX_3D.value, required=False)
    if fix not in {x.value for x in FixType}:
        f.problems.append(f"state.fix_type: {fix!r} is not one of {', '.join(x.value for x in FixType)}")
        fix = FixType.FIX_3D.value
    lat = f.get("geodesy", "origin_lat_deg", "num", 0.0)
    lon = f.get("geodesy", "origin_lon_deg", "num", 0.0)
    f.in_range("geodesy.origin_lat_deg", lat, -89, 89)
    f.in_range("geodesy.origin_lon_deg", lon, -180, 180)
    wps = _waypoints(doc, f.problems)
    params = doc.get("params", {}) if isinstance(doc.get("params", {}), dict) else {}
    f.problems += _param_problems(params)
    if f.problems:
        raise ConfigError(f.problems)
    pf = path_of(param_file)
    mf = path_of(mission_file) or (pf.with_name(f"mission-{sysid}.json") if pf is not None else None)
    return AutopilotConfig(
        sysid=sysid, role=role, endpoints=list(endpoints), zenoh_endpoint=zen, rate_hz=float(rate), pacing=pacing,
        log_dir=path_of(log_dir), param_file=pf, mission_file=mf, fix_type=FixType(fix), origin_lat_deg=float(lat),
        origin_lon_deg=float(lon), arm_on_start=arm, time_scale=float(scale), rt_priority=int(rt_priority), signing_key_file=path_of(key_file),
        params={k.upper(): v for k, v in params.items()}, waypoints=[(float(a), float(b)) for a, b in wps],
        source=source, zenoh_namespace=namespace or None,
    )
