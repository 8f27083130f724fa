"""The leader as the follower sees it: MAVLink GLOBAL_POSITION_INT (+ ATTITUDE yawspeed) ->
a leader state in the local NED frame, extrapolated to the loop's time, or nothing when stale.

Inputs (fields as MAVLink sends them):
  GLOBAL_POSITION_INT: lat, lon [degE7], vx, vy [cm/s, NED ground velocity], hdg [cdeg, 65535 = unknown]
  ATTITUDE: yawspeed [rad/s] (used while fresher than ``attitude_timeout_s``)
Output: ``estimate(now_s) -> VesselState | None`` (STYLE.md 8: None when the data is too old).

Yaw rate: ATTITUDE.yawspeed when fresh, else the heading change between the last two position
messages divided by their time difference (wrapped), low-passed with ``r_filter_tau_s``.
Extrapolation: constant speed and turn rate (a circular arc) from the last message, for
``max_extrapolation_s`` (LEAD_EXTRAP_S); leader messages typically arrive at 5-10 Hz against a 50 Hz
loop. Beyond that horizon the motion fades with ``fade_s`` (LEAD_FADE_S): the estimate goes on
along the same arc (same curvature r/u) with its speed and turn rate scaled by exp(-s/fade_s),
s = time past the horizon, so it covers fade_s (1 - exp(-s/fade_s)) more seconds of the arc and
its velocity always matches its motion. fade_s = inf is dead reckoning until the leader is lost
(``timeout_s``, FS_LEAD_TMO_S); fade_s = 0 stops the estimate at the horizon. (Before LEAD_FADE_S
the estimate froze at the horizon but kept reporting the leader's speed: over a Gilbert-Elliott
burst longer than the horizon the slot stood still while its feed-forward ran on, and the
follower fell up to 2 m/s x the overrun behind it.)
Smoothing: a new fix within ``smooth_window_m`` of the arc predicted from the previous one only
moves the estimate by ``smooth_gain`` of the difference (an alpha filter), so the 1e-7 deg
(~1 cm) quantisation of lat/lon does not reach the controller as a step every message; a larger
jump (a real manoeuvre, a reset) is taken as is.
Plausibility: with a ``gate`` (leader_gate.py) a fix implying an impossible speed, jump or
acceleration is rejected before it touches the estimate (``last_rejection`` says why), and while
the gate sees a sustained disagreement the estimate is None (the leader is lost).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.geometry import VesselState, wrap_pi
from autopilot.geodesy import GeoOrigin
from autopilot.leader_gate import LeaderGate, Rejection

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
                 smooth_gain: float = 0.05, gate: LeaderGate | None = None, fade_s: float = math.inf) -> None:
        self.gate = gate
        self.last_rejection: Rejection | None = None  # why the last rejected fix was rejected
        self.smooth_window_m = smooth_window_m
        self.smooth_gain = smooth_gain
        self.origin = origin
        self.timeout_s = timeout_s
        self.max_extrapolation_s = max_extrapolation_s
        self.fade_s = fade_s
        self.attitude_timeout_s = attitude_timeout_s
        self.r_filter_tau_s = r_filter_tau_s
        self.fix: LeaderFix | None = None
        self._r_est = 0.0
        self._yawspeed: tuple[float, float] | None = None  # (rx_time_s, rad/s)
        self.rejected = 0

    def on_global_position_int(self, rx_time_s: float, lat: int, lon: int, vx: int, vy: int, hdg: int) -> bool:
        """Feed one message; returns False (and counts it, ``last_rejection`` says why) when its
        fields are invalid or the gate finds it implausible."""
        lat_deg, lon_deg = lat * 1e-7, lon * 1e-7
        if not (-90.0 <= lat_deg <= 90.0 and -180.0 <= lon_deg <= 180.0) or not (0 <= hdg <= 35999 or hdg == HDG_UNKNOWN):
            return self._reject(Rejection("fields", "lat/lon/hdg out of range"))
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
        if self.gate is not None:
            rejection = self.gate.check(rx_time_s, prev, x, y, vn, ve)
            if rejection is not None:
                return self._reject(rejection)
        if prev is not None and 0.0 < rx_time_s - prev.rx_time_s <= self.max_extrapolation_s:
            pred = self._extrapolate(prev, rx_time_s, self.max_extrapolation_s, self.yaw_rate(rx_time_s))
            if math.hypot(x - pred.x_m, y - pred.y_m) < self.smooth_window_m:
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

    def _reject(self, why: Rejection) -> bool:
        self.rejected += 1
        self.last_rejection = why
        return False

    def on_attitude(self, rx_time_s: float, yawspeed_rads: float) -> bool:
        if not math.isfinite(yawspeed_rads) or abs(yawspeed_rads) > 10.0:
            return self._reject(Rejection("fields", "yawspeed out of range"))
        self._yawspeed = (rx_time_s, yawspeed_rads)
        return True

    def yaw_rate(self, now_s: float) -> float:
        if self._yawspeed is not None and now_s - self._yawspeed[0] <= self.attitude_timeout_s:
            return self._yawspeed[1]
        return self._r_est

    def age_s(self, now_s: float) -> float:
        return math.inf if self.fix is None else now_s - self.fix.rx_time_s

    def estimate(self, now_s: float) -> VesselState | None:
        """Leader state at now_s, or None when the last fix is older than timeout_s or the gate
        sees a sustained disagreement."""
        f = self.fix
        if f is None or now_s - f.rx_time_s > self.timeout_s:
            return None
        if self.gate is not None and self.gate.disagreeing(now_s):
            return None
        return self._extrapolate(f, now_s, self.max_extrapolation_s, self.yaw_rate(now_s), self.fade_s)

    def last_motion(self, now_s: float) -> VesselState | None:
        """The failsafe "continue on last leader motion": the last accepted fix extrapolated
        without bound, with the turn rate it had then; None when there is no fix (never heard,
        or a new FOLL_SYSID)."""
        f = self.fix
        return None if f is None else self._extrapolate(f, now_s, math.inf, self.yaw_rate(f.rx_time_s))

    @staticmethod
    def _extrapolate(f: LeaderFix, now_s: float, horizon_s: float, r: float, fade_s: float = math.inf) -> VesselState:
        dt = min(max(now_s - f.rx_time_s, 0.0), horizon_s)
        scale = 1.0
        if now_s - f.rx_time_s > horizon_s:
            dt, scale = faded(now_s - f.rx_time_s, horizon_s, fade_s)
        # exact integration of constant body velocity (u, v) and turn rate r over dt
        dpsi = r * dt
        if abs(dpsi) < 1e-9:
            bx, by = f.u_ms * dt, f.v_ms * dt
        else:
            sa, ca = math.sin(dpsi), math.cos(dpsi)
            bx = (f.u_ms * sa - f.v_ms * (1.0 - ca)) / r
            by = (f.u_ms * (1.0 - ca) + f.v_ms * sa) / r
        c, s = math.cos(f.psi_rad), math.sin(f.psi_rad)
        if scale == 1.0:
            return VesselState(f.x_m + c * bx - s * by, f.y_m + s * bx + c * by, wrap_pi(f.psi_rad + dpsi),
                               f.u_ms, f.v_ms, r)
        return VesselState(f.x_m + c * bx - s * by, f.y_m + s * bx + c * by, wrap_pi(f.psi_rad + dpsi),
                           f.u_ms * scale, f.v_ms * scale, r * scale)


def faded(age_s: float, horizon_s: float, fade_s: float) -> tuple[float, float]:
    """Past the horizon (age_s > horizon_s): (the arc time the estimate has covered, the factor on
    its speed and turn rate). Speed u e^(-s/T) along a fixed arc, s = age - horizon: the arc time
    is horizon + T (1 - e^(-s/T)) (the integral of e^(-s/T)), the factor e^(-s/T); T = inf keeps
    the motion (dead reckoning), T = 0 stops at the horizon."""
    if fade_s == math.inf:
        return age_s, 1.0
    if fade_s <= 0.0:
        return horizon_s, 0.0
    e = math.exp(-(age_s - horizon_s) / fade_s)
    return horizon_s + fade_s * (1.0 - e), e
