"""The MAVLink side of one vessel: modes, arming, commands, and the dispatch of what arrives to
the telemetry streams (mavlink_streams.py) and the PARAM protocol (mavlink_params.py).

Transport-free: ``handle(msg, now_s)`` takes a decoded pymavlink message, ``tick(now_s, telem)``
emits HEARTBEAT and the streams that are due, and every outgoing message goes through
``send(msg)`` (the process fans it out to all its endpoints). Messages addressed to another
sysid are dropped and counted. Every COMMAND_LONG / COMMAND_INT gets exactly one COMMAND_ACK
(UNSUPPORTED by default).

Modes reuse ArduRover's numbers so ground stations know them: MANUAL 0, HOLD 4, FOLLOW 6.
"""

from __future__ import annotations

import enum
import math
import threading
import time
from collections import Counter
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.mavlink_params import ParamProtocol
from autopilot.mavlink_streams import DEFAULT_INTERVALS_S, Telemetry, Streams
from autopilot.param_store import ParamEncoding, ParamStore

__all__ = ["DEFAULT_INTERVALS_S", "MavlinkVehicle", "Mode", "Telemetry"]

# Requests that name a target system: dropped (and counted) when it is another vessel's.
TARGETED = ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "COMMAND_LONG", "COMMAND_INT",
            "MISSION_REQUEST_LIST", "SET_MODE")


class Mode(enum.IntEnum):
    MANUAL = 0
    HOLD = 4
    FOLLOW = 6  # the formation controller


class MavlinkVehicle:
    def __init__(self, sysid: int, store: ParamStore, send: Callable[[object], None],
                 encoding: ParamEncoding = ParamEncoding.C_CAST, armed: bool = True, mode: Mode = Mode.FOLLOW,
                 on_param_change: Callable[[str], None] | None = None, counters: Counter | None = None) -> None:
        self.sysid = sysid
        self.store = store
        self.encoding = encoding
        self._send = send
        self.enc = mav.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.enc.robust_parsing = True
        self.armed = armed
        self.mode = mode
        self.lock = threading.RLock()
        self.counters: Counter = Counter() if counters is None else counters  # shared with the link (SYS_STATUS)
        self.streams = Streams(sysid, self.enc, self.send, self.counters, encoding)
        self.params = ParamProtocol(store, self.enc, self.send, self.statustext, self.counters, encoding,
                                    on_param_change)
        self._last_heartbeat = -math.inf
        self._last_keepalive = -math.inf  # wall clock of the last idle heartbeat
        self._telem: Telemetry | None = None

    @property
    def home(self) -> tuple[float, float] | None:
        return self.streams.home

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
        self.send(self.enc.system_time_encode(int(time.time() * 1e6), time_boot_ms & 0xFFFFFFFF))

    def tick(self, now_s: float, t: Telemetry) -> None:
        """Emit HEARTBEAT at 1 Hz and every stream that is due."""
        with self.lock:
            self._telem = t
            if self.streams.home is None and t.lat_deg is not None:
                self.streams.home = (t.lat_deg, t.lon_deg)
            if now_s - self._last_heartbeat >= 1.0 or now_s < self._last_heartbeat:
                self._last_heartbeat = now_s
                self.heartbeat(t.failsafe)
            for msg_id in self.streams.due(now_s):
                self.streams.emit(msg_id, t)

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
        if t in TARGETED and self._targeted_elsewhere(msg):
            return
        if t == "PARAM_REQUEST_LIST":
            self.params.request_list()
        elif t == "PARAM_REQUEST_READ":
            self.params.request_read(msg)
        elif t == "PARAM_SET":
            self.params.param_set(msg)
        elif t in ("COMMAND_LONG", "COMMAND_INT"):
            result = self._command(msg, t == "COMMAND_INT")
            self.send(self.enc.command_ack_encode(msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        elif t == "MISSION_REQUEST_LIST":
            self.send(self.enc.mission_count_encode(msg.get_srcSystem(), msg.get_srcComponent(), 0,
                                                    getattr(msg, "mission_type", 0)))
        elif t == "SET_MODE":
            self._set_mode(int(msg.custom_mode))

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
            if not (math.isfinite(p1) and math.isfinite(p2)):
                return mav.MAV_RESULT_DENIED
            return mav.MAV_RESULT_ACCEPTED if self.streams.set_interval(int(p1), p2) else mav.MAV_RESULT_DENIED
        if c == mav.MAV_CMD_REQUEST_MESSAGE:
            if not math.isfinite(p1) or self._telem is None:
                return mav.MAV_RESULT_DENIED
            return mav.MAV_RESULT_ACCEPTED if self.streams.emit(int(p1), self._telem) else mav.MAV_RESULT_DENIED
        if c == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self.streams.emit(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, self._telem or Telemetry(0))
            return mav.MAV_RESULT_ACCEPTED
        return mav.MAV_RESULT_UNSUPPORTED
