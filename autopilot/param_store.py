"""Persistent parameter store with MAVLink value encoding.

One table (``autopilot.control.params.PARAM_TABLE`` plus the vehicle rows of
``VEHICLE_PARAM_TABLE``) drives validation, the MAVLink PARAM protocol and persistence.

- ``set(name, value)`` validates (range, NaN, type) and raises ``ParamError`` naming the
  parameter; an accepted value is written to disk atomically (temp file + fsync + rename), so it
  survives a restart and a crash never leaves a half-written file. When it cannot be written
  (disk full, read-only, the directory gone: any OSError) the change is not applied either and
  ``ParamStorageError`` (a ParamError) says so: a value the GCS sees is always one a restart keeps.
- A parameter file that cannot be parsed at start is never overwritten: it is renamed to
  ``<name>.corrupt-<UTC time>`` (kept for the operator) and the defaults are used, with a
  ``load_errors`` line saying where it went (logged as an error; pre-arm refuses "param file
  unreadable"). If it cannot be moved aside, or cannot be read at all (permissions, I/O error),
  nothing is stored (every PARAM_SET refused) rather than overwrite it.
- MAVLink carries every value in a float32 ``param_value``. Integer and enum rows are
  ``MAV_PARAM_TYPE_INT32``: with ``C_CAST`` encoding (ArduPilot / MAVProxy) the float holds the
  integer's value; with ``BYTEWISE`` (PX4 / MAVSDK) it holds the integer's bytes. The vehicle
  advertises one in AUTOPILOT_VERSION; ``encode``/``decode`` implement both. C_CAST is exact only
  for |value| <= 2**24 (float32 mantissa): every integer row of the table stays far below that.
"""

from __future__ import annotations

import enum
import json
import math
import os
import struct
import time
from pathlib import Path
from typing import Any

from autopilot.atomic_file import write_text_atomic
from autopilot.control.params import PARAM_TABLE, ControllerParams, ParamError, ParamSpec

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9


class ParamEncoding(enum.Enum):
    C_CAST = "c_cast"
    BYTEWISE = "bytewise"


class LeaderPath(enum.IntEnum):
    """Path of the `leader` role (a moving target its own control point tracks)."""

    LINE = 0
    CIRCLE = 1
    WAYPOINTS = 2  # the vessel file's [leader] waypoints (local NED, m), joined by LEAD_RADIUS_M turns


class LeaderLostAction(enum.IntEnum):
    """What a follower does when the leader's data is older than FS_LEAD_TMO_S."""

    HOLD = 0  # hold position (station keeping)
    STOP = 1  # zero thrust and torque
    CONTINUE = 2  # follow the last leader motion for FS_GRACE_S, then HOLD


class BatteryMonitor(enum.IntEnum):
    """Where BATTERY_STATUS comes from (battery.py). The numbers follow ArduPilot's BATT_MONITOR
    where the meaning matches (0 none; 4 a monitor of voltage and current, which GCSs show as
    %/V/A)."""

    NONE = 0  # no battery reported (onboard, until the boat's driver publishes one)
    SIM = 4  # the SITL model of battery.py, voltage and current


# ARMING_CHECK bits (ArduPilot's numbering where the meaning matches, so MAVProxy reads them right)
ARMING_CHECK_ALL = 1
ARMING_CHECK_POSITION = 1 << 3  # ArduPilot "GPS": fresh own state with a position fix
ARMING_CHECK_PARAMS = 1 << 5  # ArduPilot "Parameters": a consistent parameter set
ARMING_CHECK_BATTERY = 1 << 8  # ArduPilot "Battery": above BATT_LOW_PCT
ARMING_CHECK_LEADER = 1 << 16  # ours: a follower has a fresh leader fix


def _f(name, default, unit, lo, hi, description):
    return ParamSpec(name, float, default, unit, lo, hi, description)


VEHICLE_PARAM_TABLE: tuple[ParamSpec, ...] = (
    ParamSpec("FOLL_SYSID", int, 1, "", 1, 255, "MAVLink sysid of the vessel to follow (leader, or another follower)"),
    _f("FORM_DIST_M", 5.0, "m", 0.0, 1000.0, "formation slot: distance l_d of the control point from the leader"),
    _f("FORM_ANG_DEG", 90.0, "deg", -180.0, 180.0, "formation slot: angle phi_d from the leader's heading (+90 starboard)"),
    _f("FS_LEAD_TMO_S", 1.0, "s", 0.05, 60.0, "leader data older than this -> failsafe action"),
    ParamSpec("FS_LEAD_ACT", LeaderLostAction, LeaderLostAction.HOLD, "", 0, 2,
              "leader-lost action: hold / stop / continue on last leader motion for FS_GRACE_S"),
    _f("FS_GRACE_S", 3.0, "s", 0.0, 60.0, "continue action: how long to extrapolate the lost leader"),
    _f("FS_STATE_TMO_S", 0.3, "s", 0.02, 10.0, "own state older than this -> zero command"),
    ParamSpec("LEAD_PATH", LeaderPath, LeaderPath.LINE, "", 0, 2,
              "leader role: path to fly: line, circle, or the vessel file's waypoints"),
    _f("LEAD_SPEED_MS", 2.0, "m/s", 0.0, 8.0, "leader role: speed along the path"),
    _f("LEAD_HDG_DEG", 90.0, "deg", -360.0, 360.0, "leader role: initial course of the path (from north, clockwise)"),
    _f("LEAD_RADIUS_M", 30.0, "m", 5.0, 10000.0, "leader role: circle radius / turn radius between waypoints"),
    ParamSpec("LEAD_TURN", int, 1, "", -1, 1, "leader role: circle direction, +1 starboard (clockwise), -1 port"),
    ParamSpec("ARMING_CHECK", int, ARMING_CHECK_ALL, "", 0, (1 << 17) - 1,
              "pre-arm checks: 1 all, 0 none, else the sum of 8 own position, 32 parameters, 256 battery, "
              "65536 leader fix"),
    ParamSpec("BATT_MONITOR", BatteryMonitor, BatteryMonitor.NONE, "", 0, 4,
              "battery source: 0 none, 4 the SITL model (battery.py)"),
    _f("BATT_CAP_KWH", 1000.0, "kWh", 0.1, 1e5, "SITL battery: usable energy when full"),
    _f("BATT_V_FULL", 806.4, "V", 1.0, 2000.0, "SITL battery: open-circuit voltage when full"),
    _f("BATT_V_EMPTY", 576.0, "V", 1.0, 2000.0, "SITL battery: open-circuit voltage when empty"),
    _f("BATT_R_OHM", 0.05, "Ohm", 0.0, 10.0, "SITL battery: internal resistance (voltage sag I R)"),
    _f("BATT_HOTEL_KW", 5.0, "kW", 0.0, 1000.0, "SITL battery: constant load of the electronics and pumps"),
    _f("BATT_PROP_EFF", 0.6, "", 0.05, 1.0, "SITL battery: propulsion efficiency, shaft power / electrical power"),
    _f("BATT_LOW_PCT", 20.0, "%", 0.0, 100.0, "battery below this: low (warning, arming refused)"),
    # the plausibility gate on leader fixes (leader_gate.py); appended, so no index moves
    _f("FOLL_JUMP_M", 20.0, "m", 0.5, 1e5,
       "leader fix farther than this (+ FOLL_ACC_MAX_MSS dt^2/2) from its prediction: rejected"),
    _f("FOLL_SPD_MAX_MS", 15.0, "m/s", 0.5, 100.0, "leader fix reporting a ground speed above this: rejected"),
    _f("FOLL_ACC_MAX_MSS", 5.0, "m/s/s", 0.1, 100.0, "leader fix implying a larger acceleration: rejected"),
)

ALL_PARAMS: tuple[ParamSpec, ...] = PARAM_TABLE + VEHICLE_PARAM_TABLE

# What the autopilot flies by default: the `practical` preset of REPORT.md (50 Hz sampled data,
# realistic actuator limits for the ~120 t hull, disturbance unknown), on the paper's
# straight-line gains. The control table's own defaults are the law as printed. A test checks
# that the scenarios' [presets.practical] tables agree with this.
PRACTICAL_DEFAULTS: dict[str, Any] = {
    "YAW_MODE": "cp_rate", "SW_FN": "sat", "DIST_FF": 0, "FF_MODE": "geometry", "CP_OFFSET_M": 10.0,
    "K_PER_D": 0.15, "DERIV_TAU_S": 0.1, "SMC_LAM1": 2.0, "SMC_ETA1": 20000.0, "SMC_PHI1": 0.5,
    "U_REF_MIN_MS": 0.0, "U_REF_MAX_MS": 2.9, "YR_MAX": 0.5, "YR_LAM": 1.0, "YR_ETA": 2e6, "YR_PHI": 0.02,
    "TAU_U_MAX_N": 2e5, "TAU_R_MAX_NM": 1e7,
}
_BY_NAME = {p.name: p for p in ALL_PARAMS}
assert len(_BY_NAME) == len(ALL_PARAMS) and all(len(p.name) <= 16 for p in ALL_PARAMS)


def _is_int(spec: ParamSpec) -> bool:
    return spec.kind is int or (isinstance(spec.kind, type) and issubclass(spec.kind, enum.IntEnum))


def mav_type(spec: ParamSpec) -> int:
    return MAV_PARAM_TYPE_INT32 if _is_int(spec) else MAV_PARAM_TYPE_REAL32


def encode(spec: ParamSpec, value: Any, encoding: ParamEncoding) -> float:
    """Value -> MAVLink float32 param_value."""
    if not _is_int(spec):
        return float(value)
    i = int(value)
    if encoding is ParamEncoding.C_CAST:
        return float(i)
    return struct.unpack("<f", struct.pack("<i", i))[0]


def decode(spec: ParamSpec, param_value: float, param_type: int, encoding: ParamEncoding) -> Any:
    """MAVLink param_value (as received, a float32) -> value for ``spec``; raises ParamError."""
    if _is_int(spec):
        if param_type not in (MAV_PARAM_TYPE_INT32, 1, 2, 3, 4, 5):  # INT8..INT32 and UINT8..UINT32
            if param_type == MAV_PARAM_TYPE_REAL32 and encoding is ParamEncoding.C_CAST:
                pass  # some GCSs send REAL32 for everything in C_CAST mode
            else:
                raise ParamError(f"{spec.name}: expected an integer parameter type, got MAV_PARAM_TYPE {param_type}")
        if encoding is ParamEncoding.BYTEWISE and param_type != MAV_PARAM_TYPE_REAL32:
            return struct.unpack("<i", struct.pack("<f", param_value))[0]
        if not math.isfinite(param_value) or not float(param_value).is_integer():
            raise ParamError(f"{spec.name}: expected an integer, got {param_value!r}")
        return int(param_value)
    if param_type != MAV_PARAM_TYPE_REAL32:
        raise ParamError(f"{spec.name}: expected MAV_PARAM_TYPE_REAL32, got {param_type}")
    if not math.isfinite(param_value):  # inf (unlimited) is for a vessel file, never a radio link
        raise ParamError(f"{spec.name}: {param_value} is not finite")
    return float(param_value)


def _round32(spec: ParamSpec, value: Any) -> Any:
    """What survives a float32 round trip (MAVLink's representation)."""
    if _is_int(spec) or not math.isfinite(value):
        return value
    return struct.unpack("<f", struct.pack("<f", value))[0]


class ParamStorageError(ParamError):
    """A valid value that could not be stored (so it was not applied)."""


class ParamStore:
    """Current values of every parameter, persisted as JSON at ``path`` (None: memory only)."""

    def __init__(self, path: str | Path | None, overrides: dict[str, Any] | None = None) -> None:
        self.path = Path(path) if path else None
        self.values: dict[str, Any] = {p.name: p.default for p in ALL_PARAMS}
        for name, v in PRACTICAL_DEFAULTS.items():
            self.values[name] = self.spec(name).coerce(v)
        self.load_errors: list[str] = []
        self._no_store_reason = ""  # set when a corrupt file could not be moved aside: never overwrite it
        for name, v in (overrides or {}).items():
            self.values[name.upper()] = self.spec(name).coerce(v)
        if self.path and self.path.exists():
            self._load()

    @staticmethod
    def default(name: str) -> Any:
        spec = ParamStore.spec(name)
        return spec.coerce(PRACTICAL_DEFAULTS.get(spec.name, spec.default))

    @staticmethod
    def spec(name: str) -> ParamSpec:
        try:
            return _BY_NAME[name.upper()]
        except KeyError:
            raise ParamError(f"unknown parameter {name!r}") from None

    def _load(self) -> None:
        try:
            stored = json.loads(self.path.read_text())
            if not isinstance(stored, dict):
                raise ValueError("not a JSON object")
        except OSError as exc:  # there but not readable (permissions, I/O error): leave it alone
            self._no_store_reason = f"{self.path.name} could not be read"
            self.load_errors.append(f"{self.path}: unreadable ({exc}); using defaults; parameter changes will "
                                    "not be stored")
            return
        except ValueError as exc:  # bad JSON, not UTF-8, not an object: corrupt, kept aside
            self.load_errors.append(f"{self.path}: unreadable ({exc}); using defaults; {self._move_aside()}")
            return
        for name, v in stored.items():
            if isinstance(v, str) and v in ("inf", "-inf"):
                v = float(v)  # JSON has no infinity: stored as a string
            try:
                self.values[self.spec(name).name] = self.spec(name).coerce(v)
            except ParamError as exc:
                self.load_errors.append(f"{self.path}: {exc}; kept {self.values.get(name.upper())!r}")

    def _move_aside(self) -> str:
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        aside = self.path.with_name(f"{self.path.name}.corrupt-{stamp}")
        n = 1
        while aside.exists():
            aside, n = self.path.with_name(f"{self.path.name}.corrupt-{stamp}-{n}"), n + 1
        try:
            os.rename(self.path, aside)
        except OSError as exc:
            self._no_store_reason = f"corrupt {self.path.name} could not be moved aside"
            return f"could not move it aside ({exc}): parameter changes will not be stored"
        return f"kept as {aside.name}"

    def get(self, name: str) -> Any:
        try:
            return self.values[name]  # a canonical name (every call in the loop, ~20 a tick)
        except KeyError:
            return self.values[self.spec(name).name]

    def set(self, name: str, value: Any) -> Any:
        """Validate, store (float32-rounded like MAVLink will show it) and persist atomically."""
        spec = self.spec(name)
        v = _round32(spec, spec.coerce(value))
        if spec.kind is float and not spec.lo <= v <= spec.hi:  # rounding pushed it out
            v = spec.coerce(value)
        candidate = dict(self.values)
        candidate[spec.name] = v
        self._validate_whole(candidate)
        try:
            self._save(candidate)
        except OSError as exc:
            raise ParamStorageError(f"{spec.name}: not stored ({exc.strerror or exc})") from exc
        self.values = candidate
        return v

    def _validate_whole(self, values: dict[str, Any]) -> None:
        ControllerParams(**{p.key: values[p.name] for p in PARAM_TABLE})
        if values["BATT_V_EMPTY"] >= values["BATT_V_FULL"]:
            raise ParamError(f"BATT_V_EMPTY {values['BATT_V_EMPTY']:g} V must be below BATT_V_FULL "
                             f"{values['BATT_V_FULL']:g} V")

    def controller_params(self) -> ControllerParams:
        return ControllerParams(**{p.key: self.values[p.name] for p in PARAM_TABLE})

    def _save(self, values: dict[str, Any]) -> None:
        if self.path is None:
            return
        if self._no_store_reason:
            raise OSError(self._no_store_reason)
        plain = {k: (int(v) if isinstance(v, enum.IntEnum) else v) for k, v in values.items()}
        text = json.dumps({k: (str(v) if isinstance(v, float) and not math.isfinite(v) else v)
                           for k, v in plain.items()}, indent=1, sort_keys=True)
        write_text_atomic(self.path, text + "\n")

    def index_of(self, name: str) -> int:
        return [p.name for p in ALL_PARAMS].index(self.spec(name).name)

    def __len__(self) -> int:
        return len(ALL_PARAMS)
