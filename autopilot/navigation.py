"""The onboard state estimator: ``Navigator``, between the own-state fixes and the controller.

With real sensing the controller must not see raw fixes: heading noise alone moves the control
point d = 10 m ahead by d·σψ (0.3° -> 5 cm). A complementary (alpha-beta) filter per channel, at
the control rate, fusing what a GNSS/INS or GNSS + compass + gyro boat provides:

    predict over dt:  (x, y) += dt R(ψ) (u, v);   ψ += dt r          (kinematics, eq. (1) top rows)
    correct:          each channel c += α_c (measured c - c),  α_c = 1 - exp(-dt / τ_c)
                      (heading wrapped to ±π)

τ = NAV_POS_TAU_S for x, y; NAV_HDG_TAU_S for ψ; NAV_VEL_TAU_S for u, v; NAV_RATE_TAU_S for r
(0: take the measurement as is). A position or heading fix is then smoothed over τ while the
motion between fixes comes from the velocities, which are themselves smoothed over their own,
shorter τ: noise on ψ shrinks by ~sqrt(dt / 2τ) for little lag. NAV_LATENCY_S: the fixes are
that old; the output is the estimate carried forward by that much (constant u, v, r).

Tuning (README robustness paragraph, ``usv-sim robustness``): τ_ψ = 2 s takes the rtk case's
5 cm heading-noise error to a few mm; τ_v = 0.2 s, τ_r = 0.1 s keep the yaw-rate loop (bandwidth
~1 rad/s) and the lag compensation unaffected (τ_v = 1 s or τ_r = 0.5 s multiply the `gnss` cell's
error by 3-5). τ_pos (default 1 s) trades the fixes' noise against drift of the velocity-aided
prediction, so it belongs to the sensor grade; the `gnss` cell runs 4 s. There the 1 m position
noise, not the 2° heading noise, is what reaches the slot (`own-gnss` at 20 poses: 0.107 m;
heading noise off 0.105 m, position noise off 0.064 m); position noise shrinks by ~sqrt(dt / 2τ);
swept on 10 `gnss` poses per scenario: τ_pos = 1 / 4 / 8 / 16 s -> RMS median 0.187 / 0.144 /
0.142 / 0.144 m (line), 0.186 / 0.127 / 0.120 / 0.137 m (circle), worst lowest at 4 s. (As the
default, 4 s moved the impaired lockstep run, RTK-grade noise, 1.35 cm from its simulation, over
the 1 cm tests/test_impaired_lockstep.py allows.) Pure (no I/O): the autopilot process and the
simulator run the same object.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.control import VesselState, wrap_pi
from autopilot.control.batch_math import wrap_pi as bm_wrap_pi


def _alpha(dt_s: float, tau_s: float) -> float:
    return 1.0 if tau_s <= 0.0 else 1.0 - math.exp(-dt_s / tau_s)


class Navigator:
    def __init__(self, pos_tau_s: float, hdg_tau_s: float, vel_tau_s: float, rate_tau_s: float,
                 latency_s: float = 0.0) -> None:
        self.tau = (pos_tau_s, hdg_tau_s, vel_tau_s, rate_tau_s)
        self.latency_s = latency_s
        self.est: list[float] | None = None  # x, y, psi, u, v, r at the fixes' time

    @classmethod
    def from_params(cls, p) -> "Navigator | None":
        """From ControllerParams (NAV_* rows); None when NAV_ENABLE = 0."""
        if not p.nav_enable:
            return None
        return cls(p.nav_pos_tau_s, p.nav_hdg_tau_s, p.nav_vel_tau_s, p.nav_rate_tau_s, p.nav_latency_s)

    @classmethod
    def carry(cls, old: "Navigator | None", p) -> "Navigator | None":
        """After a parameter change: the new settings, carrying on from old's estimate."""
        new = cls.from_params(p)
        if new is not None and old is not None:
            new.est = old.est
        return new

    def reset(self) -> None:
        self.est = None

    def update(self, dt_s: float, meas: VesselState) -> VesselState:
        m = (meas.x_m, meas.y_m, meas.psi_rad, meas.u_ms, meas.v_ms, meas.r_rads)
        if self.est is None or not dt_s > 0.0:
            self.est = list(m)
        else:
            x, y, psi, u, v, r = self.est
            c, s = math.cos(psi), math.sin(psi)
            x, y, psi = x + dt_s * (c * u - s * v), y + dt_s * (s * u + c * v), psi + dt_s * r
            a_p, a_h, a_v, a_r = (_alpha(dt_s, t) for t in self.tau)
            x += a_p * (m[0] - x)
            y += a_p * (m[1] - y)
            psi = wrap_pi(psi + a_h * wrap_pi(m[2] - psi))
            u += a_v * (m[3] - u)
            v += a_v * (m[4] - v)
            r += a_r * (m[5] - r)
            self.est = [x, y, psi, u, v, r]
        return self._forward(self.latency_s)

    def _forward(self, dt_s: float) -> VesselState:
        x, y, psi, u, v, r = self.est
        if dt_s > 0.0:
            c, s = math.cos(psi + 0.5 * r * dt_s), math.sin(psi + 0.5 * r * dt_s)  # midpoint heading
            x, y, psi = x + dt_s * (c * u - s * v), y + dt_s * (s * u + c * v), wrap_pi(psi + r * dt_s)
        return VesselState(x, y, psi, u, v, r)


class BatchNavigator:
    """Navigator over L lanes at once (the batch studies of sitl_plant/study/batch_sim.py): the
    same predict / correct / carry-forward arithmetic per lane, term by term (the same bits).
    The NAV_* time constants and latency may differ per lane (scalars or (L,) arrays)."""

    def __init__(self, pos_tau_s, hdg_tau_s, vel_tau_s, rate_tau_s, latency_s) -> None:
        self.tau = (pos_tau_s, hdg_tau_s, vel_tau_s, rate_tau_s)
        self.latency_s = latency_s
        self.est = None  # (6, L): x, y, psi, u, v, r at the fixes' time

    @classmethod
    def from_batch_params(cls, p) -> "BatchNavigator | None":
        """From autopilot.control.batch.BatchParams; None when NAV_ENABLE = 0."""
        if not np.all(p.nav_enable):
            return None
        return cls(p.nav_pos_tau_s, p.nav_hdg_tau_s, p.nav_vel_tau_s, p.nav_rate_tau_s, p.nav_latency_s)

    def update(self, dt_s: float, meas: np.ndarray) -> np.ndarray:
        """meas (L, 6) -> the estimate (L, 6) the controllers get."""
        m = [meas[:, j] for j in range(6)]
        if self.est is None or not dt_s > 0.0:
            self.est = [a.copy() for a in m]
        else:
            x, y, psi, u, v, r = self.est
            c, s = np.cos(psi), np.sin(psi)
            x, y, psi = x + dt_s * (c * u - s * v), y + dt_s * (s * u + c * v), psi + dt_s * r
            with np.errstate(divide="ignore", invalid="ignore"):
                a_p, a_h, a_v, a_r = (np.where(t <= 0.0, 1.0, 1.0 - np.exp(-dt_s / t)) for t in self.tau)
            x = x + a_p * (m[0] - x)
            y = y + a_p * (m[1] - y)
            psi = bm_wrap_pi(psi + a_h * bm_wrap_pi(m[2] - psi))
            u = u + a_v * (m[3] - u)
            v = v + a_v * (m[4] - v)
            r = r + a_r * (m[5] - r)
            self.est = [x, y, psi, u, v, r]
        return self._forward(self.latency_s)

    def _forward(self, dt_s) -> np.ndarray:
        x, y, psi, u, v, r = self.est
        c, s = np.cos(psi + 0.5 * r * dt_s), np.sin(psi + 0.5 * r * dt_s)  # midpoint heading
        on = np.asarray(dt_s) > 0.0
        fwd = (np.where(on, x + dt_s * (c * u - s * v), x), np.where(on, y + dt_s * (s * u + c * v), y),
               np.where(on, bm_wrap_pi(psi + r * dt_s), psi), u, v, r)
        return np.asfortranarray(np.stack(np.broadcast_arrays(*fwd), axis=1))
