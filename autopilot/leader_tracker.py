"""The leader as the follower sees it: MAVLink GLOBAL_POSITION_INT (+ ATTITUDE yawspeed) ->
a leader state in the local NED frame, extrapolated to the loop's time, or nothing when stale.

Inputs (fields as MAVLink sends them):
  GLOBAL_POSITION_INT: lat, lon [degE7], vx, vy [cm/s, NED ground velocity], hdg [cdeg, 65535 = unknown]
  ATTITUDE: yawspeed [rad/s] (used while fresher than ``attitude_timeout_s``)
Output: ``estimate(now_s) -> VesselState | None`` (STYLE.md 8: None when the data is too old).

Yaw rate: ATTITUDE.yawspeed when fresh, else the heading change between the last two position
messages divided by their time difference (wrapped), low-passed with ``r_filter_tau_s``.
Extrapolation: constant speed and turn rate (a circular arc) from the last message, at most
``max_extrapolation_s`` ahead; leader messages typically arrive at 5-10 Hz against a 50 Hz loop.
Smoothing: a new fix within ``smooth_window_m`` of the arc predicted from the previous one only
moves the estimate by ``smooth_gain`` of the difference (an alpha filter), so the 1e-7 deg
(~1 cm) quantisation of lat/lon does not reach the controller as a step every message; a larger
jump (a real manoeuvre, a reset) is taken as is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.geometry import VesselState, wrap_pi
from autopilot.geodesy import GeoOrigin

HDG_UNKNOWN = 65535
MIN_SPEED_FOR_COURSE_MS = 0.2  # below this the course from (vx, vy) is noise


@dataclass(frozen=True)
class LeaderFix:
    rx_time_s: float
    x_m: float
    y_m: float
    psi_rad: float
    u_ms: float
    v_ms: float


class LeaderTracker:
    def __init__(self, origin: GeoOrigin, timeout_s: float = 1.0, max_extrapolation_s: float = 0.5,
                 attitude_timeout_s: float = 0.5, r_filter_tau_s: float = 0.5, smooth_window_m: float = 0.1,
                 smooth_gain: float = 0.05) -> None:
        self.smooth_window_m = smooth_window_m
        self.smooth_gain = smooth_gain
        self.origin = origin
        self.timeout_s = timeout_s
        self.max_extrapolation_s = max_extrapolation_s
        self.attitude_timeout_s = attitude_timeout_s
        self.r_filter_tau_s = r_filter_tau_s
        self.fix: LeaderFix | None = None
        self._r_est = 0.0
        self._yawspeed: tuple[float, float] | None = None  # (rx_time_s, rad/s)
        self.rejected = 0

    def on_global_position_int(self, rx_time_s: float, lat: int, lon: int, vx: int, vy: int, hdg: int) -> bool:
        """Feed one message; returns False (and counts it) when its fields are invalid."""
        lat_deg, lon_deg = lat * 1e-7, lon * 1e-7
        if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0) or not (0 <= hdg <= 35999 or hdg == HDG_UNKNOWN):
            self.rejected += 1
            return False
        vn, ve = vx * 0.01, vy * 0.01
        if hdg != HDG_UNKNOWN:
            psi = wrap_pi(math.radians(hdg * 0.01))
        elif math.hypot(vn, ve) >= MIN_SPEED_FOR_COURSE_MS:
            psi = math.atan2(ve, vn)  # course over ground stands in for heading
        elif self.fix is not None:
            psi = self.fix.psi_rad
        else:
            psi = 0.0
        x, y = self.origin.to_local(lat_deg, lon_deg)
        prev = self.fix
        if prev is not None and 0.0 < rx_time_s - prev.rx_time_s <= self.max_extrapolation_s:
            pred = self.estimate(rx_time_s)
            if pred is not None and math.hypot(x - pred.x_m, y - pred.y_m) < self.smooth_window_m:
                x = pred.x_m + self.smooth_gain * (x - pred.x_m)
                y = pred.y_m + self.smooth_gain * (y - pred.y_m)
        c, s = math.cos(psi), math.sin(psi)
        fix = LeaderFix(rx_time_s, x, y, psi, c * vn + s * ve, -s * vn + c * ve)
        if prev is not None and rx_time_s > prev.rx_time_s:
            dt = rx_time_s - prev.rx_time_s
            r_meas = wrap_pi(psi - prev.psi_rad) / dt
            a = dt / (self.r_filter_tau_s + dt)
            self._r_est += a * (r_meas - self._r_est)
        self.fix = fix
        return True

    def on_attitude(self, rx_time_s: float, yawspeed_rads: float) -> bool:
        if not math.isfinite(yawspeed_rads) or abs(yawspeed_rads) > 10.0:
            self.rejected += 1
            return False
        self._yawspeed = (rx_time_s, yawspeed_rads)
        return True

    def yaw_rate(self, now_s: float) -> float:
        if self._yawspeed is not None and now_s - self._yawspeed[0] <= self.attitude_timeout_s:
            return self._yawspeed[1]
        return self._r_est

    def age_s(self, now_s: float) -> float:
        return math.inf if self.fix is None else now_s - self.fix.rx_time_s

    def estimate(self, now_s: float, timeout_s: float | None = None, max_extrapolation_s: float | None = None,
                 r_rads: float | None = None) -> VesselState | None:
        """Leader state at now_s, or None when the last message is older than timeout_s.

        The overrides serve the failsafe "continue on last leader motion": an unbounded
        extrapolation of the last fix with the turn rate it had then."""
        f = self.fix
        if f is None or now_s - f.rx_time_s > (self.timeout_s if timeout_s is None else timeout_s):
            return None
        r = self.yaw_rate(now_s) if r_rads is None else r_rads
        horizon = self.max_extrapolation_s if max_extrapolation_s is None else max_extrapolation_s
        dt = min(max(now_s - f.rx_time_s, 0.0), horizon)
        # exact integration of constant body velocity (u, v) and turn rate r over dt
        dpsi = r * dt
        if abs(dpsi) < 1e-9:
            bx, by = f.u_ms * dt, f.v_ms * dt
        else:
            sa, ca = math.sin(dpsi), math.cos(dpsi)
            bx = (f.u_ms * sa - f.v_ms * (1.0 - ca)) / r
            by = (f.u_ms * (1.0 - ca) + f.v_ms * sa) / r
        c, s = math.cos(f.psi_rad), math.sin(f.psi_rad)
        return VesselState(f.x_m + c * bx - s * by, f.y_m + s * bx + c * by, wrap_pi(f.psi_rad + dpsi),
                           f.u_ms, f.v_ms, r)
