"""Telemetry -> MAVLink messages, one pure function per stream (mavlink_streams.py schedules them).

Each encoder takes (encoder, Telemetry, Streams) and returns the messages to send ([] when there
is nothing true to say yet, e.g. no position before the first own state). Units as MAVLink
wants them: degE7, cm/s, cdeg, mV, cA, mAh, hJ.

Big packs: BATTERY_STATUS carries cell voltages as uint16 mV; a pack above 65.534 V is split over
the cells as the spec says (cell i = 65534 mV until the rest fits), continuing in voltages_ext;
SYS_STATUS.voltage_battery cannot hold it and says UINT16_MAX ("not sent"). Currents beyond
int16 cA (327.67 A) are clamped, as ArduPilot does.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mav

from autopilot import __version__
from autopilot.param_store import ParamEncoding

U16_MAX = 65535
S = mav  # short alias for the sensor-bit constants below
POSITION_BITS = S.MAV_SYS_STATUS_SENSOR_GPS | S.MAV_SYS_STATUS_AHRS
CONTROL_BITS = (S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | S.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                | S.MAV_SYS_STATUS_SENSOR_YAW_POSITION)
ALWAYS_BITS = S.MAV_SYS_STATUS_LOGGING | S.MAV_SYS_STATUS_PREARM_CHECK


def _i16(x: float) -> int:
    return int(max(-32768, min(32767, round(x))))


def _boot(t) -> int:
    return t.time_boot_ms & 0xFFFFFFFF


def sensor_bits(t) -> tuple[int, int, int]:
    """(present, enabled, health) of SYS_STATUS, from what the loop knows (module docstring of
    mavlink_streams.py)."""
    present = POSITION_BITS | ALWAYS_BITS | (CONTROL_BITS if t.commands else 0)
    enabled = POSITION_BITS | ALWAYS_BITS | (CONTROL_BITS if t.commands and t.armed else 0)
    health = S.MAV_SYS_STATUS_GEOFENCE | (CONTROL_BITS if t.commands else 0)
    if t.fix_type >= mav.GPS_FIX_TYPE_2D_FIX:  # a fresh own state: heading known
        health |= S.MAV_SYS_STATUS_AHRS
    if t.fix_type >= mav.GPS_FIX_TYPE_3D_FIX:
        health |= S.MAV_SYS_STATUS_SENSOR_GPS
    health |= (S.MAV_SYS_STATUS_LOGGING if t.logging_ok else 0) | (S.MAV_SYS_STATUS_PREARM_CHECK if t.prearm() else 0)
    if t.battery is not None:
        present |= S.MAV_SYS_STATUS_SENSOR_BATTERY
        enabled |= S.MAV_SYS_STATUS_SENSOR_BATTERY
        health |= 0 if t.battery.low else S.MAV_SYS_STATUS_SENSOR_BATTERY
    return present, enabled, health


def sys_status(e, t, streams) -> list:
    c, b = streams.counters, t.battery
    present, enabled, health = sensor_bits(t)
    mv = U16_MAX if b is None or b.voltage_v * 1e3 >= U16_MAX else int(b.voltage_v * 1e3)
    ca = -1 if b is None else _i16(b.current_a * 100)
    pct = -1 if b is None else int(round(b.remaining_pct))
    return [e.sys_status_encode(present, enabled, health, 0, mv, ca, pct, min(c["dropped_wrong_target"], 65535), 0,
                                min(c["rejected_param"], 65535), min(c["rejected_input"], 65535),
                                min(c["rejected_mission"], 65535), 0)]


def global_position_int(e, t, streams) -> list:
    """The position while it is live: nothing without a fresh fix (a stale one is not broadcast;
    GPS_RAW_INT says NO_FIX meanwhile)."""
    if t.lat_deg is None or t.fix_type < mav.GPS_FIX_TYPE_2D_FIX or not (-90 <= t.lat_deg <= 90 and -180 <= t.lon_deg <= 180):
        return []
    c, s = math.cos(t.psi_rad), math.sin(t.psi_rad)
    vn, ve = t.u_ms * c - t.v_ms * s, t.u_ms * s + t.v_ms * c
    hdg = int(round(math.degrees(t.psi_rad) % 360.0 * 100)) % 36000
    return [e.global_position_int_encode(_boot(t), int(round(t.lat_deg * 1e7)), int(round(t.lon_deg * 1e7)), 0, 0,
                                         _i16(vn * 100), _i16(ve * 100), 0, hdg)]


def gps_raw_int(e, t, streams) -> list:
    """The state source as a GNSS receiver: its fix, position and velocity over ground; accuracy
    and satellites unknown (UINT16_MAX / 255)."""
    if t.lat_deg is None:
        return [e.gps_raw_int_encode(_boot(t) * 1000, t.fix_type, 0, 0, 0, U16_MAX, U16_MAX, U16_MAX, U16_MAX, 255)]
    c, s = math.cos(t.psi_rad), math.sin(t.psi_rad)
    vn, ve = t.u_ms * c - t.v_ms * s, t.u_ms * s + t.v_ms * c
    sog = math.hypot(vn, ve)
    cog = int(round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100)) % 36000 if sog > 0.2 else U16_MAX
    return [e.gps_raw_int_encode(_boot(t) * 1000, t.fix_type, int(round(t.lat_deg * 1e7)), int(round(t.lon_deg * 1e7)),
                                 0, U16_MAX, U16_MAX, min(int(round(sog * 100)), U16_MAX - 1), cog, 255)]


def attitude(e, t, streams) -> list:
    if t.lat_deg is None:  # no own state yet: no attitude to report
        return []
    return [e.attitude_encode(_boot(t), 0.0, 0.0, t.psi_rad, 0.0, 0.0, t.r_rads)]


def vfr_hud(e, t, streams) -> list:
    """A boat has no airspeed sensor: airspeed = speed over ground (as ArduRover reports it)."""
    if t.lat_deg is None:
        return []
    sog = math.hypot(t.u_ms, t.v_ms)
    hdg = int(round(math.degrees(t.psi_rad) % 360.0)) % 360
    return [e.vfr_hud_encode(sog, sog, hdg, int(round(min(abs(t.throttle_pct), 100.0))), 0.0, 0.0)]


def extended_sys_state(e, t, streams) -> list:
    """A surface vessel is never in the air: landed_state ON_GROUND (MAVSDK: in_air false)."""
    return [e.extended_sys_state_encode(mav.MAV_VTOL_STATE_UNDEFINED, mav.MAV_LANDED_STATE_ON_GROUND)]


def named_value_float(e, t, streams) -> list:
    if not math.isfinite(t.dist_err_m):
        return []
    return [e.named_value_float_encode(_boot(t), b"FORM_DERR", t.dist_err_m),
            e.named_value_float_encode(_boot(t), b"FORM_AERR", t.angle_err_rad)]


def home_position(e, t, streams) -> list:
    if streams.home is None:
        return []
    lat, lon = streams.home
    return [e.home_position_encode(int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0],
                                   0.0, 0.0, 0.0, _boot(t) * 1000)]


def cell_voltages_mv(voltage_v: float) -> tuple[list[int], list[int]]:
    """(voltages[10], voltages_ext[4]) for a pack of ``voltage_v``, split as the spec says."""
    rest = max(int(round(voltage_v * 1e3)), 0)
    cells = []
    while len(cells) < 14 and (rest > 0 or not cells):
        cells.append(min(rest, U16_MAX - 1))
        rest -= cells[-1]
    main = cells[:10] + [U16_MAX] * (10 - len(cells[:10]))
    ext = cells[10:] + [0] * (4 - len(cells[10:]))
    return main, ext


def battery_status(e, t, streams) -> list:
    b = t.battery
    if b is None:
        return []
    main, ext = cell_voltages_mv(b.voltage_v)
    state = mav.MAV_BATTERY_CHARGE_STATE_LOW if b.low else mav.MAV_BATTERY_CHARGE_STATE_OK
    t_left = 0 if not math.isfinite(b.time_remaining_s) else min(int(b.time_remaining_s), 2**31 - 1)
    return [e.battery_status_encode(0, mav.MAV_BATTERY_FUNCTION_PROPULSION, mav.MAV_BATTERY_TYPE_LION, 32767, main,
                                    _i16(b.current_a * 100), min(int(b.consumed_ah * 1e3), 2**31 - 1),
                                    min(int(b.consumed_j / 100), 2**31 - 1), int(round(b.remaining_pct)), t_left,
                                    state, ext)]


def autopilot_version(e, sysid: int, encoding: ParamEncoding):
    caps = (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
            | mav.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
            | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT  # every vessel: a follower refuses uploads in them
            | (mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST if encoding is ParamEncoding.C_CAST
               else mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE))
    major, minor, patch = (int(x) for x in __version__.split(".")[:3])
    sw = (major << 24) | (minor << 16) | (patch << 8) | mav.FIRMWARE_VERSION_TYPE_OFFICIAL
    return e.autopilot_version_encode(caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, sysid)


ENCODERS = {
    mav.MAVLINK_MSG_ID_SYS_STATUS: sys_status, mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    mav.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int, mav.MAVLINK_MSG_ID_ATTITUDE: attitude,
    mav.MAVLINK_MSG_ID_VFR_HUD: vfr_hud, mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: extended_sys_state,
    mav.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: named_value_float, mav.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    mav.MAVLINK_MSG_ID_BATTERY_STATUS: battery_status,
}
