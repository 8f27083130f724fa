"""The MAVLink side of one vessel: telemetry streams, the PARAM protocol, commands, modes.

Transport-free: ``handle(msg, now_s)`` takes a decoded pymavlink message, ``tick(now_s, telem)``
emits the streams that are due, and every outgoing message goes through ``send(msg)`` (the
process fans it out to all its endpoints). Messages addressed to another sysid are dropped and
counted. Every COMMAND_LONG / COMMAND_INT gets exactly one COMMAND_ACK (UNSUPPORTED by default).

Modes reuse ArduRover's numbers so ground stations know them: MANUAL 0, HOLD 4, FOLLOW 6.
"""

from __future__ import annotations

import enum
import math
import threading
from collections import Counter
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot import __version__
from autopilot.control.params import ParamError
from autopilot.param_store import ALL_PARAMS, ParamEncoding, ParamStore, decode, encode, mav_type


class Mode(enum.IntEnum):
    MANUAL = 0
    HOLD = 4
    FOLLOW = 6  # the formation controller


@dataclass
class Telemetry:
    """What the loop knows now, for the streams (None = not available)."""

    time_boot_ms: int
    lat_deg: float | None = None
    lon_deg: float | None = None
    x_n_m: float = 0.0
    y_e_m: float = 0.0
    psi_rad: float = 0.0
    u_ms: float = 0.0
    v_ms: float = 0.0
    r_rads: float = 0.0
    dist_err_m: float = math.nan
    angle_err_rad: float = math.nan
    failsafe: bool = False


DEFAULT_INTERVALS_S = {
    mav.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.1,
    mav.MAVLINK_MSG_ID_ATTITUDE: 0.1,
    mav.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 0.2,
    mav.MAVLINK_MSG_ID_HOME_POSITION: 5.0,
}


# A stream is due when its interval has passed, to within this (the loop's times are sums of floats:
# without it a 0.1 s stream on a 50 Hz loop slips to every 0.12 s now and then).
STREAM_SLACK_S = 1e-6


class MavlinkVehicle:
    def __init__(self, sysid: int, store: ParamStore, send: Callable[[object], None],
                 encoding: ParamEncoding = ParamEncoding.C_CAST, armed: bool = True, mode: Mode = Mode.FOLLOW,
                 on_param_change: Callable[[str], None] | None = None) -> None:
        self.sysid = sysid
        self.store = store
        self.encoding = encoding
        self._send = send
        self.enc = mav.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.enc.robust_parsing = True
        self.armed = armed
        self.mode = mode
        self.lock = threading.RLock()
        self.intervals_s = dict(DEFAULT_INTERVALS_S)
        self._last_sent: dict[int, float] = {}
        self._last_heartbeat = -math.inf
        self._last_keepalive = -math.inf  # wall clock of the last idle heartbeat
        self.home: tuple[float, float] | None = None
        self.counters: Counter = Counter()
        self.on_param_change = on_param_change
        self._telem: Telemetry | None = None

    # --- outgoing ------------------------------------------------------------------------
    def send(self, msg) -> None:
        self._send(msg)

    def statustext(self, text: str, severity: int = mav.MAV_SEVERITY_INFO) -> None:
        self.send(self.enc.statustext_encode(severity, text[:50].encode()))

    def heartbeat(self, failsafe: bool) -> None:
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
        state = mav.MAV_STATE_CRITICAL if failsafe else (mav.MAV_STATE_ACTIVE if self.armed else mav.MAV_STATE_STANDBY)
        self.send(self.enc.heartbeat_encode(mav.MAV_TYPE_SURFACE_BOAT, mav.MAV_AUTOPILOT_GENERIC, base, int(self.mode),
                                            state))

    def keepalive(self, wall_s: float, failsafe: bool) -> None:
        """No loop tick for a while (lockstep, plant paused): HEARTBEAT at 1 Hz of wall time, and
        nothing else: the streams' schedule (in loop time) is left alone."""
        with self.lock:
            if wall_s - self._last_keepalive >= 1.0:
                self._last_keepalive = wall_s
                self.heartbeat(failsafe)

    def system_time(self, time_boot_ms: int) -> None:
        """SYSTEM_TIME: in lockstep, sent after each tick's telemetry (the followers' watermark)."""
        import time

        self.send(self.enc.system_time_encode(int(time.time() * 1e6), time_boot_ms & 0xFFFFFFFF))

    def tick(self, now_s: float, t: Telemetry) -> None:
        """Emit HEARTBEAT at 1 Hz and every stream that is due."""
        with self.lock:
            self._telem = t
            if self.home is None and t.lat_deg is not None:
                self.home = (t.lat_deg, t.lon_deg)
            if now_s - self._last_heartbeat >= 1.0 or now_s < self._last_heartbeat:
                self._last_heartbeat = now_s
                self.heartbeat(t.failsafe)
            for msg_id, interval in self.intervals_s.items():
                if interval is None or interval <= 0:
                    continue
                last = self._last_sent.get(msg_id, -math.inf)
                if now_s - last >= interval - STREAM_SLACK_S or now_s < last:
                    self._last_sent[msg_id] = now_s
                    self._emit(msg_id, t)

    def _emit(self, msg_id: int, t: Telemetry) -> bool:
        e = self.enc
        if msg_id == mav.MAVLINK_MSG_ID_SYS_STATUS:
            c = self.counters
            self.send(e.sys_status_encode(0, 0, 0, 0, 0, -1, -1, min(c["dropped_wrong_target"], 65535), 0,
                                          min(c["rejected_param"], 65535), min(c["rejected_input"], 65535), 0, 0))
        elif msg_id == mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            if t.lat_deg is None or not (-90 <= t.lat_deg <= 90 and -180 <= t.lon_deg <= 180):
                return False
            c, s = math.cos(t.psi_rad), math.sin(t.psi_rad)
            vn, ve = t.u_ms * c - t.v_ms * s, t.u_ms * s + t.v_ms * c
            hdg = int(round(math.degrees(t.psi_rad) % 360.0 * 100)) % 36000
            self.send(e.global_position_int_encode(t.time_boot_ms & 0xFFFFFFFF, int(round(t.lat_deg * 1e7)),
                                                   int(round(t.lon_deg * 1e7)), 0, 0, _i16(vn * 100), _i16(ve * 100),
                                                   0, hdg))
        elif msg_id == mav.MAVLINK_MSG_ID_ATTITUDE:
            if t.lat_deg is None:  # no own state yet: no attitude to report
                return False
            self.send(e.attitude_encode(t.time_boot_ms & 0xFFFFFFFF, 0.0, 0.0, t.psi_rad, 0.0, 0.0, t.r_rads))
        elif msg_id == mav.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT:
            if math.isfinite(t.dist_err_m):
                self.send(e.named_value_float_encode(t.time_boot_ms & 0xFFFFFFFF, b"FORM_DERR", t.dist_err_m))
                self.send(e.named_value_float_encode(t.time_boot_ms & 0xFFFFFFFF, b"FORM_AERR", t.angle_err_rad))
        elif msg_id == mav.MAVLINK_MSG_ID_HOME_POSITION:
            if self.home is None:
                return False
            self.send(e.home_position_encode(int(self.home[0] * 1e7), int(self.home[1] * 1e7), 0, 0.0, 0.0, 0.0,
                                             [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0))
        elif msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            caps = (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                    | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                    | (mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST if self.encoding is ParamEncoding.C_CAST
                       else mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE))
            major, minor, patch = (int(x) for x in __version__.split(".")[:3])
            sw = (major << 24) | (minor << 16) | (patch << 8) | 0xFF
            self.send(e.autopilot_version_encode(caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, self.sysid))
        else:
            return False
        return True

    def _param_value(self, index: int, encoding: ParamEncoding | None = None) -> None:
        spec = ALL_PARAMS[index]
        value = encode(spec, self.store.get(spec.name), encoding or self.encoding)
        self.send(self.enc.param_value_encode(spec.name.encode(), value, mav_type(spec), len(ALL_PARAMS), index))

    # --- incoming ------------------------------------------------------------------------
    def handle(self, msg, now_s: float) -> None:
        with self.lock:
            self._handle(msg, now_s)

    def _targeted_elsewhere(self, msg) -> bool:
        ts = getattr(msg, "target_system", 0)
        if ts not in (0, self.sysid):
            self.counters["dropped_wrong_target"] += 1
            return True
        return False

    def _handle(self, msg, now_s: float) -> None:
        t = msg.get_type()
        if t in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "COMMAND_LONG", "COMMAND_INT",
                 "MISSION_REQUEST_LIST", "SET_MODE"):
            if self._targeted_elsewhere(msg):
                return
        if t == "PARAM_REQUEST_LIST":
            for i in range(len(ALL_PARAMS)):
                self._param_value(i)
        elif t == "PARAM_REQUEST_READ":
            if msg.param_index >= 0:
                if msg.param_index < len(ALL_PARAMS):
                    self._param_value(msg.param_index)
            else:
                self._read_by_name(_pid(msg.param_id))
        elif t == "PARAM_SET":
            self._param_set(_pid(msg.param_id), msg.param_value, msg.param_type)
        elif t in ("COMMAND_LONG", "COMMAND_INT"):
            result = self._command(msg, t == "COMMAND_INT")
            self.send(self.enc.command_ack_encode(msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        elif t == "MISSION_REQUEST_LIST":
            self.send(self.enc.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(), 0,
                                                    getattr(msg, "mission_type", 0)))
        elif t == "SET_MODE":
            self._set_mode(int(msg.custom_mode))

    def _read_by_name(self, name: str) -> None:
        try:
            self._param_value(self.store.index_of(name))
        except ParamError:
            self.counters["rejected_param"] += 1
            self.statustext(f"PARAM {name}: unknown", mav.MAV_SEVERITY_WARNING)

    def _param_set(self, name: str, value: float, ptype: int) -> None:
        try:
            spec = self.store.spec(name)
        except ParamError:
            self.counters["rejected_param"] += 1
            self.statustext(f"PARAM_SET {name}: unknown parameter", mav.MAV_SEVERITY_WARNING)
            return
        enc = self.encoding
        if ptype != mav.MAV_PARAM_TYPE_REAL32 and math.isfinite(value) and value != 0.0 and abs(value) < 1.2e-38:
            # A denormal float in an integer PARAM_SET is an integer's bytes: a BYTEWISE client
            # (MAVSDK, QGC on PX4). Decode and echo in its encoding; integral values are C_CAST.
            enc = ParamEncoding.BYTEWISE
        try:
            self.store.set(spec.name, decode(spec, value, ptype, enc))
            changed = True
        except ParamError as exc:
            self.counters["rejected_param"] += 1
            self.statustext(f"PARAM_SET refused: {exc}"[:50], mav.MAV_SEVERITY_WARNING)
            changed = False
        self._param_value(self.store.index_of(spec.name), enc)  # always echo the current value
        if changed and self.on_param_change:
            self.on_param_change(spec.name)

    def _set_mode(self, custom: int) -> bool:
        try:
            mode = Mode(custom)
        except ValueError:
            return False
        if mode != self.mode:
            self.mode = mode
            self.statustext(f"mode {mode.name}")
        return True

    def _command(self, msg, is_int: bool) -> int:
        c = msg.command
        p1, p2 = msg.param1, msg.param2
        if c == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            if p1 not in (0.0, 1.0):
                return mav.MAV_RESULT_DENIED
            arm = p1 == 1.0
            if arm != self.armed:
                self.armed = arm
                self.statustext("armed" if arm else "disarmed")
            return mav.MAV_RESULT_ACCEPTED
        if c == mav.MAV_CMD_DO_SET_MODE:
            if not math.isfinite(p2):
                return mav.MAV_RESULT_DENIED
            return mav.MAV_RESULT_ACCEPTED if self._set_mode(int(p2)) else mav.MAV_RESULT_DENIED
        if c == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            if not (math.isfinite(p1) and math.isfinite(p2)) or int(p1) not in DEFAULT_INTERVALS_S:
                return mav.MAV_RESULT_DENIED
            mid = int(p1)
            self.intervals_s[mid] = (DEFAULT_INTERVALS_S[mid] if p2 == 0 else (None if p2 < 0 else p2 * 1e-6))
            return mav.MAV_RESULT_ACCEPTED
        if c == mav.MAV_CMD_REQUEST_MESSAGE:
            if not math.isfinite(p1) or self._telem is None:
                return mav.MAV_RESULT_DENIED
            return mav.MAV_RESULT_ACCEPTED if self._emit(int(p1), self._telem) else mav.MAV_RESULT_DENIED
        if c == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._emit(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, self._telem or Telemetry(0))
            return mav.MAV_RESULT_ACCEPTED
        return mav.MAV_RESULT_UNSUPPORTED


def _pid(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode(errors="replace")
    return raw.split("\x00", 1)[0].strip()


def _i16(x: float) -> int:
    return int(max(-32768, min(32767, round(x))))
