"""The vehicle's telemetry streams: what the loop knows (``Telemetry``), each stream's interval
(settable with MAV_CMD_SET_MESSAGE_INTERVAL), and the encoding of every stream message.

``due(now_s)`` yields the stream ids whose interval has passed; ``emit(msg_id, t)`` encodes one
(False when it cannot be sent now, e.g. no position yet). Transport-free: every message goes
through ``send``.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot import __version__
from autopilot.param_store import ParamEncoding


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

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """MAV_CMD_SET_MESSAGE_INTERVAL: 0 = default, < 0 = off; False for a message we do not stream."""
        if msg_id not in DEFAULT_INTERVALS_S:
            return False
        self.intervals_s[msg_id] = (DEFAULT_INTERVALS_S[msg_id] if interval_us == 0
                                    else (None if interval_us < 0 else interval_us * 1e-6))
        return True

    def emit(self, msg_id: int, t: Telemetry) -> bool:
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


def _i16(x: float) -> int:
    return int(max(-32768, min(32767, round(x))))
