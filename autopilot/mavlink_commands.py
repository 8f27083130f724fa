"""COMMAND_LONG / COMMAND_INT of one vessel: each one answered with exactly one MAV_RESULT.

    COMPONENT_ARM_DISARM (400)     arm after the pre-arm checks (param2 21196: forced), disarm
    DO_SET_MODE (176)              param2 = ArduRover custom mode (vehicle_modes.py)
    SET_MESSAGE_INTERVAL (511)     a stream's interval: 0 default, < 0 off
    REQUEST_MESSAGE (512)          one message now (HOME_POSITION, AUTOPILOT_VERSION, any stream)
    GET_HOME_POSITION (410)        HOME_POSITION now
    REQUEST_AUTOPILOT_CAPABILITIES (520)
    MISSION_START (300)            leader: AUTO from param1's item (0: the current one)
    DO_SET_MISSION_CURRENT (224)   leader: the item AUTO flies to next
    anything else                  MAV_RESULT_UNSUPPORTED (RTL, LAND, TAKEOFF, ... never a silent other mode)

Results follow the MAV_RESULT definitions: DENIED for an invalid parameter (NaN, a mode number
that does not exist), TEMPORARILY_REJECTED for what waiting can fix (no position fix yet, a
pre-arm check on fresh data), FAILED for what must be fixed first (bad parameters).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mav

from autopilot.mavlink_streams import Telemetry
from autopilot.vehicle_modes import Mode


def _finite_int(x: float) -> int | None:
    return int(x) if math.isfinite(x) and float(x).is_integer() else None


class Commands:
    def __init__(self, vehicle) -> None:
        self.v = vehicle
        self._table = {
            mav.MAV_CMD_COMPONENT_ARM_DISARM: self._arm, mav.MAV_CMD_DO_SET_MODE: self._set_mode,
            mav.MAV_CMD_SET_MESSAGE_INTERVAL: self._interval, mav.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            mav.MAV_CMD_GET_HOME_POSITION: self._home, mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._caps,
            mav.MAV_CMD_MISSION_START: self._mission_start, mav.MAV_CMD_DO_SET_MISSION_CURRENT: self._mission_current,
        }

    def handle(self, msg) -> int:
        fn = self._table.get(msg.command)
        return mav.MAV_RESULT_UNSUPPORTED if fn is None else fn(msg)

    def _arm(self, msg) -> int:
        if msg.param1 not in (0.0, 1.0):
            return mav.MAV_RESULT_DENIED
        return self.v.arm(msg.param1 == 1.0, force=msg.param2 == 21196.0)

    def _set_mode(self, msg) -> int:
        custom = _finite_int(msg.param2)
        return mav.MAV_RESULT_DENIED if custom is None else self.v.set_mode(custom)

    def _interval(self, msg) -> int:
        if not (math.isfinite(msg.param1) and math.isfinite(msg.param2)):
            return mav.MAV_RESULT_DENIED
        return mav.MAV_RESULT_ACCEPTED if self.v.streams.set_interval(int(msg.param1), msg.param2) \
            else mav.MAV_RESULT_DENIED

    def _emit(self, msg_id: int) -> int:
        s = self.v.streams
        if msg_id == mav.MAVLINK_MSG_ID_MISSION_CURRENT and self.v.mission is not None:
            self.v.mission.send_current()
            return mav.MAV_RESULT_ACCEPTED
        if not s.knows(msg_id):
            return mav.MAV_RESULT_DENIED
        t = self.v.telemetry or Telemetry(0)
        return mav.MAV_RESULT_ACCEPTED if s.emit(msg_id, t) else mav.MAV_RESULT_TEMPORARILY_REJECTED

    def _request_message(self, msg) -> int:
        msg_id = _finite_int(msg.param1)
        return mav.MAV_RESULT_DENIED if msg_id is None else self._emit(msg_id)

    def _home(self, msg) -> int:
        return self._emit(mav.MAVLINK_MSG_ID_HOME_POSITION)

    def _caps(self, msg) -> int:
        return self._emit(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION)

    def _mission_start(self, msg) -> int:
        if self.v.mission is None or Mode.AUTO not in self.v.modes:
            return mav.MAV_RESULT_UNSUPPORTED
        first = _finite_int(msg.param1)
        if first is None or (first and not self.v.mission.set_current(first)):
            return mav.MAV_RESULT_DENIED
        return self.v.set_mode(int(Mode.AUTO))

    def _mission_current(self, msg) -> int:
        if self.v.mission is None:
            return mav.MAV_RESULT_UNSUPPORTED
        seq = _finite_int(msg.param1)
        return mav.MAV_RESULT_ACCEPTED if seq is not None and self.v.mission.set_current(seq) \
            else mav.MAV_RESULT_DENIED
