"""One follower's formation controller: the cascade of the paper as a pure object.

    formation errors (2)-(10) -> shunting filter (14)-(16) -> virtual velocity (12)/(17)
      -> derivative estimates -> dynamic controller (18)-(30) or (31)-(32) -> limits

Inputs are explicit (own state, leader state, desired geometry, an optional disturbance
estimate); ``update(dt_s, ...)`` returns the command (tau_u, tau_r) and a status record of every
internal quantity. No I/O, no clocks, no globals: the caller owns time and transport.

Sampled data: the caller runs ``update`` once per control period T and holds the command (ZOH).
Within ``update`` the shunting state integrates the interval ending now with the error measured
now, the sliding-surface integrals use the rectangle rule with the current error, and the
derivative estimates are the dirty derivative of derivative.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from .backstepping import backstepping_surge, backstepping_yaw
from .derivative import DirtyDerivative, LeadCompensator
from .geometry import FormationErrors, Geometry, VesselState, formation_errors
from .limits import clamp, integrate_conditionally
from .params import ControllerParams, DynamicLaw, FeedForward, SwitchFn, VirtualLaw, YawMode
from .shunting import shunting_step
from .sliding_mode import (
    HullModel,
    SurgeGains,
    SwayGains,
    YawRateGains,
    surge_smc,
    sway_yaw_smc,
    yaw_rate_smc,
)
from .virtual_velocity import backstepping_velocity, bioinspired_velocity


@dataclass(frozen=True, slots=True)
class Disturbance:
    """Estimate of the environmental loads W = (d_u, d_v, d_r) of eq. (1), body frame.

    The paper's law uses W as if it were measured; an onboard autopilot passes zeros (or an
    observer's estimate). Ignored unless DIST_FF = 1.
    """

    du_n: float = 0.0
    dv_n: float = 0.0
    dr_nm: float = 0.0


NO_DISTURBANCE = Disturbance()


@dataclass(frozen=True, slots=True)
class Command:
    tau_u_n: float
    tau_r_nm: float


class ControllerStatus(NamedTuple):
    """Every internal quantity of one update (for logs, plots and tests).

    A NamedTuple: cheap to build at the control rate and to stack into arrays for a log."""

    e_x_m: float
    e_y_m: float
    e_psi_rad: float
    dist_m: float
    angle_rad: float
    v_x: float  # shunting outputs (= raw errors under the backstepping virtual law)
    v_y: float
    v_psi: float
    gamma_u_ms: float  # virtual velocities
    gamma_v_ms: float
    gamma_r_rads: float
    gamma_u_dot: float
    gamma_v_dot: float
    r_ref_rads: float  # yaw-rate reference of the yaw channel (Gamma_r, or the cp_rate reference)
    s_surge: float  # s1 (18) (nan under backstepping)
    s_yaw: float  # s2 (23) or s_r (nan under backstepping)
    int_surge: float
    int_yaw: float
    tau_u_unsat_n: float
    tau_r_unsat_nm: float
    tau_u_n: float
    tau_r_nm: float
    sat_u: bool
    sat_r: bool
    fault: bool  # non-finite intermediate result: command zeroed, internal state reset

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return cls._fields


class FormationController:
    """Per-vessel controller. Construct with a validated ``ControllerParams``.

    Size: the whole cascade is one object on purpose: its filter states (shunting, integrals,
    derivative and lead filters) must move together (``with_params``, ``reset``, the fault path).
    """

    def __init__(self, params: ControllerParams) -> None:
        self.params = params
        p = params
        self.hull = HullModel(p.mdl_m11, p.mdl_m22, p.mdl_m33, p.mdl_d11, p.mdl_d22, p.mdl_d33)
        bl = p.sw_fn == SwitchFn.SAT
        self._surge_gains = SurgeGains(p.smc_lam1, p.smc_eta1, p.smc_phi1, bl)
        self._sway_gains = SwayGains(p.smc_lam2, p.smc_eta2, p.smc_phi2, p.smc_kv, p.kv_sign, p.sw2_sign,
                                     p.uf_min_ms, bl)
        self._yaw_rate_gains = YawRateGains(p.yr_lam, p.yr_eta, p.yr_phi, bl)
        self._d_gu = DirtyDerivative(p.deriv_tau_s)
        self._d_gv = DirtyDerivative(p.deriv_tau_s)
        self._d_gr = DirtyDerivative(p.deriv_tau_s)
        self._d_dv = DirtyDerivative(0.0)
        self._lead_u = LeadCompensator(p.act_lag_u_s, p.act_lead_alpha)
        self._lead_r = LeadCompensator(p.act_lag_r_s, p.act_lead_alpha)
        self.reset()

    def with_params(self, params: ControllerParams) -> "FormationController":
        """A controller with new parameters that carries on from this one's filter states, so a
        gain change in flight does not restart the shunting model or the integrals."""
        new = FormationController(params)
        new.v_x, new.v_y, new.v_psi = self.v_x, self.v_y, self.v_psi
        new.int_surge, new.int_yaw = self.int_surge, self.int_yaw
        for a, b in ((self._d_gu, new._d_gu), (self._d_gv, new._d_gv), (self._d_gr, new._d_gr), (self._d_dv, new._d_dv)):
            b._z, b._primed = a._z, a._primed
        for a, b in ((self._lead_u, new._lead_u), (self._lead_r, new._lead_r)):
            b._x, b._y, b._primed = a._x, a._y, a._primed
        return new

    def reset(self) -> None:
        """Initial filter states: V = 0, integrals = 0, derivative filters unprimed."""
        self.v_x = self.v_y = self.v_psi = 0.0
        self.int_surge = 0.0
        self.int_yaw = 0.0
        for d in (self._d_gu, self._d_gv, self._d_gr, self._d_dv, self._lead_u, self._lead_r):
            d.reset()

    def update(
        self,
        dt_s: float,
        own: VesselState,
        leader: VesselState,
        geom: Geometry,
        dist: Disturbance = NO_DISTURBANCE,
    ) -> tuple[Command, ControllerStatus]:
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        for label, obj in (("own", own), ("leader", leader), ("geom", geom), ("dist", dist)):
            for f in obj.__slots__:
                val = getattr(obj, f)
                if not math.isfinite(val):
                    raise ValueError(f"{label}.{f} is not finite: {val!r}")
        try:
            cmd, status = self._update(dt_s, own, leader, geom, dist)
        except (OverflowError, ZeroDivisionError, ValueError):
            # ValueError: math domain error from cos/remainder of an overflowed angle sum
            cmd, status = None, None
        if cmd is None or not (math.isfinite(cmd.tau_u_n) and math.isfinite(cmd.tau_r_nm)):
            # A finite but extreme input overflowed somewhere: fail safe, never emit NaN/inf.
            self.reset()
            cmd = Command(0.0, 0.0)
            status = self._fault_status(own, leader, geom)
        return cmd, status

    # ------------------------------------------------------------------------------------
    def _update(self, dt, own, leader, geom, dist):
        p = self.params
        u, v, r = own.u_ms, own.v_ms, own.r_rads
        err: FormationErrors = formation_errors(own, leader, geom, p.cp_offset_m)  # (2)-(10)
        vx, vy, vp, g_u, g_v, g_r = self._virtual_velocity(dt, err, leader, r, geom)
        g_u_dot = self._d_gu.update(g_u, dt)
        g_v_dot = self._d_gv.update(g_v, dt)
        if p.dist_ff:
            d_u, d_v, d_r = dist.du_n, dist.dv_n, dist.dr_nm
            d_v_dot = self._d_dv.update(d_v, dt)
        else:
            d_u = d_v = d_r = d_v_dot = 0.0
        tau_u_unsat, tau_u, s_surge, int_u_new = self._surge(dt, u, v, r, g_u, g_u_dot, d_u)
        r_ref, tau_r_unsat, tau_r, s_yaw, int_r_new = self._yaw(dt, u, v, r, tau_u, g_v, g_v_dot, g_r,
                                                                (d_u, d_v, d_v_dot, d_r))
        if not all(map(math.isfinite, (tau_u, tau_r, vx, vy, vp, int_u_new, int_r_new))):
            return None, None
        self.v_x, self.v_y, self.v_psi = vx, vy, vp
        self.int_surge, self.int_yaw = int_u_new, int_r_new
        status = ControllerStatus(
            err.e_x_m, err.e_y_m, err.e_psi_rad, err.dist_m, err.angle_rad,
            vx, vy, vp, g_u, g_v, g_r, g_u_dot, g_v_dot, r_ref, s_surge, s_yaw,
            int_u_new, int_r_new, tau_u_unsat, tau_r_unsat, tau_u, tau_r,
            tau_u != tau_u_unsat, tau_r != tau_r_unsat, False,
        )
        return Command(tau_u, tau_r), status

    def _virtual_velocity(self, dt, err, leader, r, geom):
        """Shunting states (16) and virtual velocities (17), or raw errors and (12); Gamma_u clamped."""
        p = self.params
        d = p.cp_offset_m
        if p.virtual == VirtualLaw.BIOINSPIRED:
            vx = shunting_step(self.v_x, err.e_x_m, p.sh_a1, p.sh_b1, p.sh_d1, dt, p.sh_disc)  # (16)
            vy = shunting_step(self.v_y, err.e_y_m, p.sh_a2, p.sh_b2, p.sh_d2, dt, p.sh_disc)
            vp = shunting_step(self.v_psi, err.e_psi_rad, p.sh_a3, p.sh_b3, p.sh_d3, dt, p.sh_disc)
            k = p.k_per_d * d if p.k_per_d > 0.0 else p.k
            ff = err.e_psi_rad if p.ff_mode == FeedForward.GEOMETRY else None
            g_u, g_v, g_r = bioinspired_velocity(err, vx, vy, vp, leader, r, geom, d, k, p.k3, p.vl_sign, ff)  # (17)
        else:
            vx, vy, vp = err.e_x_m, err.e_y_m, err.e_psi_rad
            g_u, g_v, g_r = backstepping_velocity(err, leader, r, geom, d, p.k1, p.k2, p.k3, p.vl_sign)  # (12)
        g_u = min(max(g_u, p.u_ref_min_ms), p.u_ref_max_ms)
        return vx, vy, vp, g_u, g_v, g_r

    def _surge(self, dt, u, v, r, g_u, g_u_dot, d_u):
        """Surge channel: SMC (18)-(22) with conditional integration, or backstepping (31); limited.
        Returns (tau_u unsaturated, tau_u, s1 or nan, new surge integral)."""
        p = self.params
        int_u_new = self.int_surge
        if p.dynamic == DynamicLaw.SMC:
            inc_u = (u - g_u) * dt
            sm = surge_smc(self.hull, u, v, r, g_u, g_u_dot, self.int_surge + inc_u, self._surge_gains, d_u)  # (18)-(22)
            tau_u_unsat, s_surge = sm.tau_u_n, sm.s1
            # d tau_u / d int = -eta1 lam1 sw'(s1) <= 0
            int_u_new = integrate_conditionally(self.int_surge, inc_u, -1.0, tau_u_unsat, p.tau_u_max_n)
        else:
            tau_u_unsat = backstepping_surge(self.hull, u, v, r, g_u, g_u_dot, p.bs_k6)  # (31)
            s_surge = math.nan
        tau_u_unsat = self._lead_u.update(tau_u_unsat, dt)  # thruster-lag compensation (ACT_LAG_U_S)
        return tau_u_unsat, clamp(tau_u_unsat, p.tau_u_max_n), s_surge, int_u_new

    def _yaw(self, dt, u, v, r, tau_u, g_v, g_v_dot, g_r, loads):
        """Yaw channel: the printed sway SMC (23)-(30), the cp_rate yaw-rate loop, or backstepping (32).
        Returns (r_ref, tau_r unsaturated, tau_r, s2 / s_r or nan, new yaw integral)."""
        p, hull = self.params, self.hull
        d_u, d_v, d_v_dot, d_r = loads
        int_r_new = self.int_yaw
        if p.yaw_mode == YawMode.CP_RATE:
            # Lateral row at the control point: v_F + d r_F = Gamma_v + d r_F  (Gamma_v holds -d r_F)
            r_ref = clamp(r + (g_v - v) / p.cp_offset_m, p.yr_max)
        else:
            r_ref = g_r
        r_ref_dot = self._d_gr.update(r_ref, dt)
        if p.dynamic == DynamicLaw.SMC and p.yaw_mode == YawMode.PRINTED:
            u_dot = (hull.m22 * v * r - hull.d11 * u + tau_u + d_u) / hull.m11  # surge row of (1)
            inc_r = (v - g_v) * dt
            sw = sway_yaw_smc(hull, u, v, r, u_dot, g_v, g_v_dot, self.int_yaw + inc_r, self._sway_gains,
                              d_v, d_v_dot, d_r)  # (23)-(30)
            tau_r_unsat, s_yaw = sw.tau_r_nm, sw.s2
            int_r_new = integrate_conditionally(self.int_yaw, inc_r, float(p.sw2_sign), tau_r_unsat, p.tau_r_max_nm)
        elif p.dynamic == DynamicLaw.SMC:
            inc_r = (r - r_ref) * dt
            yr = yaw_rate_smc(hull, u, v, r, r_ref, r_ref_dot, self.int_yaw + inc_r, self._yaw_rate_gains, d_r)
            tau_r_unsat, s_yaw = yr.tau_r_nm, yr.s_r
            int_r_new = integrate_conditionally(self.int_yaw, inc_r, -1.0, tau_r_unsat, p.tau_r_max_nm)
        else:
            tau_r_unsat = backstepping_yaw(hull, u, v, r, r_ref, r_ref_dot, p.bs_k7)  # (32)
            s_yaw = math.nan
        tau_r_unsat = self._lead_r.update(tau_r_unsat, dt)  # thruster-lag compensation (ACT_LAG_R_S)
        return r_ref, tau_r_unsat, clamp(tau_r_unsat, p.tau_r_max_nm), s_yaw, int_r_new

    def idle_status(self) -> ControllerStatus:
        """The status of a tick the controller did not run (no leader yet): zero command."""
        nan = math.nan
        return ControllerStatus(*([nan] * 20), 0.0, 0.0, False, False, False)

    def _fault_status(self, own, leader, geom) -> ControllerStatus:
        nan = math.nan
        return ControllerStatus(*([nan] * 20), 0.0, 0.0, False, False, True)
