"""Plausibility gate on the leader's fixes (DESIGN.md, trust boundaries): a GLOBAL_POSITION_INT
that carries FOLL_SYSID is believed only if the motion it implies is one a hull can make.

Checks, against the last accepted fix (``prev``), in this order; the first that fails names the
rejection:
  speed  the reported ground speed |(vx, vy)| > FOLL_SPD_MAX_MS
  jump   the position is farther from the constant-velocity prediction of ``prev`` than
         FOLL_JUMP_M + a_max dt^2 / 2 (the most a hull accelerating at FOLL_ACC_MAX_MSS can deviate
         from the prediction over the dt since ``prev``, on top of the fixed jump allowance)
  accel  the velocity change since ``prev``, over max(dt, MIN_ACCEL_DT_S), > FOLL_ACC_MAX_MSS
No ``prev`` (the first fix, or a new FOLL_SYSID): only the speed check applies.

The prediction is not bounded in time: a leader silent for dt is expected within a radius that
grows as dt^2, so a leader that went quiet and comes back where a hull could be is re-acquired,
and one that comes back far away is not until the radius covers it (or an operator sets
FOLL_SYSID again, which starts a new tracker).

Disagreement: rejections that keep coming (each within ``disagree_s`` of the one before) for
longer than ``disagree_s`` (FS_LEAD_TMO_S) mean two sources claim to be the leader; the
follower cannot tell which is true, so ``disagreeing(now)`` is True until no fix has been
rejected for ``disagree_s``, and the tracker reports the leader as lost (the leader-lost
failsafe), never a pull towards either. Pure: no clocks, no I/O.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MIN_ACCEL_DT_S = 0.1  # fixes closer than this are judged over this interval (cm/s quantisation is no acceleration)


@dataclass(frozen=True)
class GateLimits:
    jump_m: float  # FOLL_JUMP_M
    speed_ms: float  # FOLL_SPD_MAX_MS
    accel_mss: float  # FOLL_ACC_MAX_MSS
    disagree_s: float  # FS_LEAD_TMO_S


@dataclass(frozen=True)
class Rejection:
    reason: str  # "speed", "jump" or "accel"
    detail: str  # for the operator: what was implausible, with units


class LeaderGate:
    def __init__(self, limits: GateLimits) -> None:
        self.limits = limits
        self._episode_start_s: float | None = None  # first rejection of the current run of rejections
        self._last_reject_s = -math.inf

    def check(self, rx_s: float, prev, x_m: float, y_m: float, vn_ms: float, ve_ms: float) -> Rejection | None:
        """None if the fix is plausible; else the rejection (recorded for ``disagreeing``).
        ``prev`` is the last accepted fix (rx_time_s, x_m, y_m, psi_rad, u_ms, v_ms in body axes)."""
        rej = self._judge(rx_s, prev, x_m, y_m, vn_ms, ve_ms)
        if rej is not None:
            if self._episode_start_s is None or rx_s - self._last_reject_s > self.limits.disagree_s:
                self._episode_start_s = rx_s
            self._last_reject_s = max(self._last_reject_s, rx_s)
        return rej

    def _judge(self, rx_s: float, prev, x_m: float, y_m: float, vn_ms: float, ve_ms: float) -> Rejection | None:
        lim = self.limits
        speed = math.hypot(vn_ms, ve_ms)
        if speed > lim.speed_ms:
            return Rejection("speed", f"speed {speed:.0f} m/s")
        if prev is None:
            return None
        dt = max(rx_s - prev.rx_time_s, 0.0)
        c, s = math.cos(prev.psi_rad), math.sin(prev.psi_rad)
        pvn, pve = c * prev.u_ms - s * prev.v_ms, s * prev.u_ms + c * prev.v_ms  # body -> NED
        miss = math.hypot(x_m - (prev.x_m + pvn * dt), y_m - (prev.y_m + pve * dt))
        if miss > lim.jump_m + 0.5 * lim.accel_mss * dt * dt:
            return Rejection("jump", f"jump {miss:.0f} m")
        accel = math.hypot(vn_ms - pvn, ve_ms - pve) / max(dt, MIN_ACCEL_DT_S)
        if accel > lim.accel_mss:
            return Rejection("accel", f"accel {accel:.1f} m/s2")
        return None

    def disagreeing(self, now_s: float) -> bool:
        """Fixes have kept being rejected for longer than disagree_s, the last within disagree_s."""
        if self._episode_start_s is None or now_s - self._last_reject_s > self.limits.disagree_s:
            return False
        return self._last_reject_s - self._episode_start_s > self.limits.disagree_s

    def in_episode(self, now_s: float) -> bool:
        """A fix was rejected within the last disagree_s (the current run of rejections goes on)."""
        return self._episode_start_s is not None and now_s - self._last_reject_s <= self.limits.disagree_s
