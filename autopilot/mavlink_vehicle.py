"""The MAVLink side of one vessel: identity, modes, arming, and the dispatch of what arrives to
the commands (mavlink_commands.py), the telemetry streams (mavlink_streams.py), the PARAM
protocol (mavlink_params.py), the mission protocol (mavlink_mission.py) and the FTP refusal
(mavlink_ftp.py).

Transport-free: ``handle(msg, now_s)`` takes a decoded pymavlink message, ``tick(now_s, telem)``
emits HEARTBEAT and the streams that are due, and every outgoing message goes through
``send(msg)`` (the process fans it out to all its endpoints). Messages addressed to another
sysid are dropped and counted. Every COMMAND_LONG / COMMAND_INT gets exactly one COMMAND_ACK.

Identity (the decision, see README "MAVLink identity"): the vehicle declares itself
ArduPilot-compatible, HEARTBEAT type MAV_TYPE_SURFACE_BOAT, autopilot MAV_AUTOPILOT_ARDUPILOTMEGA,
ArduRover mode numbers in custom_mode (vehicle_modes.py). With that, and unmodified:
  - QGroundControl picks its ArduRoverFirmwarePlugin: mode names Manual/Hold/Follow/Auto, C_CAST
    parameter decoding (its _ardupilotComponentMap is keyed on autopilot == ARDUPILOTMEGA);
  - MAVSDK maps the mode with to_flight_mode_from_ardupilot_rover_mode (HOLD -> Hold, FOLLOW ->
    FollowMe, AUTO -> Mission, MANUAL -> Manual) and reads parameters C_CAST as for ArduPilot;
  - MAVProxy names the modes with pymavlink's mode_mapping_rover and sets them by name.
The MAVLink standard-modes protocol (AVAILABLE_MODES, MAV_CMD_DO_SET_STANDARD_MODE) is not
implemented: MAVProxy 1.8 and QGC's ArduPilot plugin do not use it, so it would add a second
mode vocabulary that none of the three needs.

What the role cannot honour is refused, never replaced: a mode the role does not fly is
MAV_RESULT_UNSUPPORTED with a STATUSTEXT, so is disarming a virtual leader; arming runs the
pre-arm checks (``prearm``, prearm.py) and is refused with "PreArm: <reason>".
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.mavlink_commands import Commands
from autopilot.mavlink_ftp import refuse_ftp
from autopilot.mavlink_mission import refuse_missions
from autopilot.mavlink_params import ParamProtocol
from autopilot.mavlink_streams import DEFAULT_INTERVALS_S, Streams, Telemetry
from autopilot.param_store import ParamEncoding, ParamStore
from autopilot.vehicle_modes import ARDUROVER_MODE_NAMES, Mode, mode_name

__all__ = ["DEFAULT_INTERVALS_S", "MavlinkVehicle", "Mode", "Telemetry"]

# Requests that name a target system: dropped (and counted) when it is another vessel's.
MISSION_MESSAGES = ("MISSION_REQUEST_LIST", "MISSION_COUNT", "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_REQUEST",
                    "MISSION_REQUEST_INT", "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT")
TARGETED = ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET", "COMMAND_LONG", "COMMAND_INT", "SET_MODE",
            "FILE_TRANSFER_PROTOCOL", *MISSION_MESSAGES)
# What the vehicle reads from any sender: the requests above and a ground station's HEARTBEAT (the
# udpin reply set is made of the sources heard). The link drops the rest unparsed (frame_screen.py).
VEHICLE_MSG_IDS = frozenset(getattr(mav, f"MAVLINK_MSG_ID_{name}") for name in ("HEARTBEAT", *TARGETED))


class MavlinkVehicle:
    def __init__(self, sysid: int, store: ParamStore, send: Callable[[object], None],
                 encoding: ParamEncoding = ParamEncoding.C_CAST, armed: bool = False, mode: Mode = Mode.FOLLOW,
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
        self.commands = Commands(self)
        # What the role allows (set by the process from the role, roles/): modes it flies,
        # whether it can be disarmed, the pre-arm checks, the mission protocol (None: no missions).
        self.modes: frozenset[Mode] = frozenset(Mode)
        self.can_disarm = True
        self.prearm: Callable[[], list[tuple[int, str]]] = lambda: []
        self.mission = None
        self._last_heartbeat = -math.inf
        self._last_keepalive = -math.inf  # wall clock of the last idle heartbeat
        self._telem: Telemetry | None = None

    @property
    def home(self) -> tuple[float, float] | None:
        return self.streams.home

    @property
    def telemetry(self) -> Telemetry | None:
        return self._telem

    # --- outgoing ------------------------------------------------------------------------
    def send(self, msg) -> None:
        self._send(msg)

    def statustext(self, text: str, severity: int = mav.MAV_SEVERITY_INFO) -> None:
        self.send(self.enc.statustext_encode(severity, text[:50].encode()))

    def heartbeat(self, failsafe: bool) -> None:
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
        state = mav.MAV_STATE_CRITICAL if failsafe else (mav.MAV_STATE_ACTIVE if self.armed else mav.MAV_STATE_STANDBY)
        self.send(self.enc.heartbeat_encode(mav.MAV_TYPE_SURFACE_BOAT, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, base,
                                            int(self.mode), state))

    def keepalive(self, wall_s: float, failsafe: bool) -> None:
        """No loop tick for a while (lockstep, plant paused): HEARTBEAT at 1 Hz of wall time, and
        nothing else: the streams' schedule (in loop time) is left alone."""
        with self.lock:
            if wall_s - self._last_keepalive >= 1.0:
                self._last_keepalive = wall_s
                self.heartbeat(failsafe)
            self._wall_timers()

    def _wall_timers(self) -> None:
        """The protocols' wall-clock timers (a GCS's timeouts are wall-clock, also in lockstep)."""
        wall_s = time.monotonic()
        self.params.poll(wall_s)
        if self.mission is not None:
            self.mission.tick(wall_s)

    def system_time(self, time_boot_ms: int) -> None:
        """SYSTEM_TIME: in lockstep, sent after each tick's telemetry (the followers' watermark)."""
        self.send(self.enc.system_time_encode(int(time.time() * 1e6), time_boot_ms & 0xFFFFFFFF))

    def tick(self, now_s: float, t: Telemetry) -> None:
        """Emit HEARTBEAT at 1 Hz and every stream that is due; run the mission protocol's timers."""
        with self.lock:
            self._telem = t
            if self.streams.home is None and t.lat_deg is not None:
                self.streams.home = (t.lat_deg, t.lon_deg)
            if now_s - self._last_heartbeat >= 1.0 or now_s < self._last_heartbeat:
                self._last_heartbeat = now_s
                self.heartbeat(t.failsafe)
            for msg_id in self.streams.due(now_s):
                self.streams.emit(msg_id, t)
            self._wall_timers()

    # --- state changes -------------------------------------------------------------------
    def set_mode(self, number: int) -> int:
        """A mode change request (DO_SET_MODE, SET_MODE, or the vehicle itself): a MAV_RESULT."""
        if number not in ARDUROVER_MODE_NAMES:
            self.statustext(f"mode {number}: no such mode", mav.MAV_SEVERITY_WARNING)
            return mav.MAV_RESULT_DENIED
        if number not in {int(m) for m in self.modes}:
            self.statustext(f"mode {mode_name(number)} not available on this vessel", mav.MAV_SEVERITY_WARNING)
            return mav.MAV_RESULT_UNSUPPORTED
        mode = Mode(number)
        if mode != self.mode:
            self.mode = mode
            self.statustext(f"mode {mode.name}")
        return mav.MAV_RESULT_ACCEPTED

    def arm(self, arm: bool, force: bool = False) -> int:
        """Arm (after the pre-arm checks, unless forced) or disarm: a MAV_RESULT."""
        if arm == self.armed:
            return mav.MAV_RESULT_ACCEPTED
        if not arm and not self.can_disarm:
            self.statustext("disarm refused: a virtual leader cannot stop", mav.MAV_SEVERITY_WARNING)
            return mav.MAV_RESULT_UNSUPPORTED
        if arm and not force:
            failures = self.prearm()
            if failures:
                for _, reason in failures:
                    self.statustext(f"PreArm: {reason}", mav.MAV_SEVERITY_WARNING)
                return failures[0][0]
        self.armed = arm
        self.statustext(("armed" + (" (forced: pre-arm checks skipped)" if force else "")) if arm else "disarmed")
        return mav.MAV_RESULT_ACCEPTED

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
            self.params.request_list(time.monotonic())  # pacing is wall-clock, also in lockstep
        elif t == "PARAM_REQUEST_READ":
            self.params.request_read(msg)
        elif t == "PARAM_SET":
            self.params.param_set(msg)
        elif t in ("COMMAND_LONG", "COMMAND_INT"):
            result = self.commands.handle(msg)
            self.send(self.enc.command_ack_encode(msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
        elif t in MISSION_MESSAGES:
            self._mission_message(msg, t)
        elif t == "SET_MODE":
            self.set_mode(int(msg.custom_mode))
        elif t == "FILE_TRANSFER_PROTOCOL":
            refuse_ftp(self.enc, self.send, self.counters, msg)

    def _mission_message(self, msg, t: str) -> None:
        if self.mission is not None:
            self.mission.handle(msg, time.monotonic())
        else:
            refuse_missions(self.enc, self.send, self.statustext, self.counters, msg, t)
