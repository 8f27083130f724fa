"""The vehicle's telemetry streams: what the loop knows (``Telemetry``), each stream's interval
(settable with MAV_CMD_SET_MESSAGE_INTERVAL), and the encoding of every stream message.

``due(now_s)`` yields the stream ids whose interval has passed; ``emit(msg_id, t)`` encodes one
(False when it cannot be sent now, e.g. no position yet). Transport-free: every message goes
through ``send``.

SYS_STATUS sensor bits say only what is true (MAV_SYS_STATUS_SENSOR; present / enabled / healthy):
  GPS    present, enabled; healthy while the own state is fresh and has a position fix
  AHRS   (heading from the state source) present, enabled; healthy while the own state is fresh
  MOTOR_OUTPUTS, XY_POSITION_CONTROL, YAW_POSITION   present when the role commands the hull,
         enabled while armed, healthy (no error is detectable from here)
  LOGGING  present, enabled; healthy while the MCAP recorder is open
  BATTERY  present and enabled with a battery source; healthy above BATT_LOW_PCT
  PREARM_CHECK  present, enabled; healthy when the pre-arm checks pass (MAVSDK: is_armable)
  GEOFENCE  not present; its health bit is set ("no error": there is no fence to breach; a clear
         bit reads as a breach to MAVProxy's fence module)
GPS_RAW_INT fix_type is the state source's (config state.fix_type: the SITL plant is RTK-grade
truth) while the own state is fresh, NO_FIX when it is stale, NO_GPS before the first one.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.param_store import ParamEncoding
from autopilot.telemetry_encode import ENCODERS, autopilot_version

__all__ = ["DEFAULT_INTERVALS_S", "Streams", "Telemetry"]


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
    fix_type: int = mav.GPS_FIX_TYPE_NO_GPS  # GPS_RAW_INT fix of the own state now
    commands: bool = False  # the role drives the hull (motor outputs present)
    armed: bool = False
    throttle_pct: float = 0.0  # |tau_u| / TAU_U_MAX_N
    logging_ok: bool = True
    prearm_ok: bool = False
    prearm_check: Callable[[], bool] | None = None  # computes prearm_ok when first read (prearm())
    battery: object | None = None  # battery.BatteryReading

    def prearm(self) -> bool:
        """The pre-arm checks pass: evaluated when SYS_STATUS (1 Hz) first needs it, not every tick."""
        if self.prearm_check is not None:
            self.prearm_ok, self.prearm_check = self.prearm_check(), None
        return self.prearm_ok


DEFAULT_INTERVALS_S = {
    mav.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.1,
    mav.MAVLINK_MSG_ID_ATTITUDE: 0.1,
    mav.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 0.2,
    mav.MAVLINK_MSG_ID_HOME_POSITION: 5.0,  # QGC re-requests all streams when it misses it for 10 s
    mav.MAVLINK_MSG_ID_GPS_RAW_INT: 0.2,
    mav.MAVLINK_MSG_ID_VFR_HUD: 0.25,
    mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mav.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,  # (sent only with a battery source)
}

# A stream is due when its interval has passed, to within this (the loop's times are sums of floats:
# without it a 0.1 s stream on a 50 Hz loop slips to every 0.12 s now and then).
STREAM_SLACK_S = 1e-6


class Streams:
    def __init__(self, sysid: int, enc, send: Callable[[object], None], counters: Counter,
                 encoding: ParamEncoding) -> None:
        self.sysid = sysid
        self.enc = enc
        self.send = send
        self.counters = counters
        self.encoding = encoding  # advertised in AUTOPILOT_VERSION
        self.intervals_s = dict(DEFAULT_INTERVALS_S)
        self._last_sent: dict[int, float] = {}
        self.home: tuple[float, float] | None = None

    def due(self, now_s: float):
        for msg_id, interval in self.intervals_s.items():
            if interval is None or interval <= 0:
                continue
            last = self._last_sent.get(msg_id, -math.inf)
            if now_s - last >= interval - STREAM_SLACK_S or now_s < last:
                self._last_sent[msg_id] = now_s
                yield msg_id

    def knows(self, msg_id: int) -> bool:
        return msg_id in DEFAULT_INTERVALS_S or msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL: 0 = default, < 0 = off; False for a message we do not stream."""
        if msg_id not in DEFAULT_INTERVALS_S:
            return False
        self.intervals_s[msg_id] = (DEFAULT_INTERVALS_S[msg_id] if interval_us == 0
                                    else (None if interval_us < 0 else interval_us * 1e-6))
        return True

    def emit(self, msg_id: int, t: Telemetry) -> bool:
        if msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self.send(autopilot_version(self.enc, self.sysid, self.encoding))
            return True
        encoder = ENCODERS.get(msg_id)
        if encoder is None:
            return False
        msgs = encoder(self.enc, t, self)
        for m in msgs:
            self.send(m)
        return bool(msgs)
