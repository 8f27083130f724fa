"""One follower's formation controller: the cascade of the paper as a pure object.

    formation errors (2)-(10) -> shunting filter (14)-(16) -> virtual velocity (12)/(17)
      -> derivative estimates -> dynamic controller (18)-(30) or (31)-(32) -> limits

Inputs are explicit (own state, leader state, desired geometry, an optional disturbance
estimate); ``update(dt_s, ...)`` returns the command (tau_u, tau_r) and a status record of every
internal quantity. No I/O, no clocks, no globals: the caller owns time and transport.

One tick is the composition of the public pure functions of the modules beside this one
(geometry, shunting, virtual_velocity, derivative, sliding_mode, backstepping, limits), written
out flat here because the update runs at the control rate in Python: every choice the parameters
make is resolved once (``_bind``); a tick runs only its own variant's arithmetic, with no
intermediate records, in the same order of operations as those functions, so the result is the
same to the bit (tests/test_controller_reference.py). Each step names the function it spells out.

Sampled data: the caller runs ``update`` once per control period T and holds the command (ZOH).
Within ``update`` the shunting state integrates the interval ending now with the error measured
now, the sliding-surface integrals use the rectangle rule with the current error, and the
derivative estimates are the dirty derivative of derivative.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import atan2, copysign, cos, hypot, isfinite, nan, pi, remainder, sin
from typing import NamedTuple

from .derivative import LeadCompensator
from .geometry import TWO_PI, Geometry, VesselState
from .params import ControllerParams, DynamicLaw, FeedForward, ShuntDisc, SwitchFn, VirtualLaw, YawMode
from .shunting import shunting_step_euler, shunting_step_exact
from .sliding_mode import HullModel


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


_new_status = tuple.__new__

# The filter states that move together (with_params copies them, reset clears them)
_CARRIED = ("v_x", "v_y", "v_psi", "int_surge", "int_yaw", "_z_gu", "_z_gv", "_z_gr", "_z_dv", "_primed",
            "_dv_primed")


def _check_finite(own, leader, geom, dist) -> None:
    """The input check, field by field: raises naming the first NaN/inf field."""
    for label, obj in (("own", own), ("leader", leader), ("geom", geom), ("dist", dist)):
        for f in obj.__slots__:
            val = getattr(obj, f)
            if not isfinite(val):
                raise ValueError(f"{label}.{f} is not finite: {val!r}")


class FormationController:
    """Per-vessel controller. Construct with a validated ``ControllerParams``.

    Size: the whole cascade is one object on purpose: its filter states (shunting, integrals,
    derivative and lead filters) must move together (``with_params``, ``reset``, the fault path);
    and one tick is written out flat in it (module docstring), one method per stage and variant.
    """

    # Slots: the 30-odd per-tick constants read as fast as locals (no instance dict).
    __slots__ = (
        "params", "hull", "v_x", "v_y", "v_psi", "int_surge", "int_yaw",
        "_z_gu", "_z_gv", "_z_gr", "_z_dv", "_primed", "_dv_primed", "_lead_u", "_lead_r",
        # _bind: the variant
        "_bio", "_ff_geometry", "_shunt", "_sat", "_cp_rate", "_dist_ff", "_smc", "_lead_u_on", "_lead_r_on",
        # _bind: gains and constant products
        "_d_m", "_k_u", "_k_v", "_k3", "_vl_sign", "_sh_a1", "_sh_b1", "_sh_d1", "_sh_a2", "_sh_b2", "_sh_d2",
        "_sh_a3", "_sh_b3", "_sh_d3", "_u_ref_min_ms", "_u_ref_max_ms", "_deriv_tau_s", "_yr_max",
        "_tau_u_max_n", "_tau_r_max_nm", "_lam1", "_lam1_m11", "_eta1", "_phi1", "_two_lam2", "_lam2_sq",
        "_eta2", "_phi2", "_uf_min_ms", "_kv", "_sw2_sign", "_yr_lam", "_yr_eta", "_yr_phi", "_k6", "_k7",
        "_m22_m33", "_m11_m22", "_d22_m22", "_m22_over_m11", "_d11_over_m11", "_m11_m22_over_m33", "_d33_over_m33",
    )

    def __init__(self, params: ControllerParams) -> None:
        self.params = params
        p = params
        self.hull = HullModel(p.mdl_m11, p.mdl_m22, p.mdl_m33, p.mdl_d11, p.mdl_d22, p.mdl_d33)
        self._lead_u = LeadCompensator(p.act_lag_u_s, p.act_lead_alpha)
        self._lead_r = LeadCompensator(p.act_lag_r_s, p.act_lead_alpha)
        self._z_gu = self._z_gv = self._z_gr = self._z_dv = 0.0  # dirty-derivative states (derivative.py)
        self._bind(p)
        self.reset()

    def _bind(self, p: ControllerParams) -> None:
        """Resolve every parameter-dependent choice once: the variant's methods, and the gains and
        constant products each tick uses (the same products the pure functions form, so the same bits)."""
        m11, m22, m33, d11, d22, d33 = self.hull
        self._bio = p.virtual == VirtualLaw.BIOINSPIRED
        self._ff_geometry = p.ff_mode == FeedForward.GEOMETRY
        self._shunt = shunting_step_exact if p.sh_disc == ShuntDisc.EXACT else shunting_step_euler
        self._sat = p.sw_fn == SwitchFn.SAT  # boundary layer sat(s/phi), else sgn(s)
        self._cp_rate = p.yaw_mode == YawMode.CP_RATE
        self._dist_ff = p.dist_ff == 1
        self._lead_u_on, self._lead_r_on = p.act_lag_u_s > 0.0, p.act_lag_r_s > 0.0
        self._smc = p.dynamic == DynamicLaw.SMC
        # kinematics (2)-(17): (12) is (17) with k1, k2 in place of k
        self._d_m = p.cp_offset_m
        k = p.k_per_d * p.cp_offset_m if p.k_per_d > 0.0 else p.k
        self._k_u, self._k_v = (k, k) if self._bio else (p.k1, p.k2)
        self._k3, self._vl_sign = p.k3, float(p.vl_sign)
        self._sh_a1, self._sh_b1, self._sh_d1 = p.sh_a1, p.sh_b1, p.sh_d1
        self._sh_a2, self._sh_b2, self._sh_d2 = p.sh_a2, p.sh_b2, p.sh_d2
        self._sh_a3, self._sh_b3, self._sh_d3 = p.sh_a3, p.sh_b3, p.sh_d3
        self._u_ref_min_ms, self._u_ref_max_ms = p.u_ref_min_ms, p.u_ref_max_ms
        self._deriv_tau_s, self._yr_max = p.deriv_tau_s, p.yr_max
        self._tau_u_max_n, self._tau_r_max_nm = p.tau_u_max_n, p.tau_r_max_nm
        # dynamic controllers (18)-(32) and the yaw-rate loop
        self._lam1, self._lam1_m11, self._eta1, self._phi1 = p.smc_lam1, p.smc_lam1 * m11, p.smc_eta1, p.smc_phi1
        self._two_lam2, self._lam2_sq = 2.0 * p.smc_lam2, p.smc_lam2 * p.smc_lam2
        self._eta2, self._phi2, self._uf_min_ms = p.smc_eta2, p.smc_phi2, p.uf_min_ms
        self._kv, self._sw2_sign = p.kv_sign * p.smc_kv, float(p.sw2_sign)
        self._yr_lam, self._yr_eta, self._yr_phi = p.yr_lam, p.yr_eta, p.yr_phi
        self._k6, self._k7 = p.bs_k6, p.bs_k7
        self._m22_m33, self._m11_m22, self._d22_m22 = m22 * m33, m11 - m22, d22 / m22
        self._m22_over_m11, self._d11_over_m11 = m22 / m11, d11 / m11
        self._m11_m22_over_m33, self._d33_over_m33 = (m11 - m22) / m33, d33 / m33

    def with_params(self, params: ControllerParams) -> "FormationController":
        """A controller with new parameters that carries on from this one's filter states, so a
        gain change in flight does not restart the shunting model or the integrals."""
        new = FormationController(params)
        for name in _CARRIED:
            setattr(new, name, getattr(self, name))
        for a, b in ((self._lead_u, new._lead_u), (self._lead_r, new._lead_r)):
            b._x, b._y, b._primed = a._x, a._y, a._primed
        return new

    def reset(self) -> None:
        """Initial filter states: V = 0, integrals = 0, derivative filters unprimed."""
        self.v_x = self.v_y = self.v_psi = 0.0
        self.int_surge = 0.0
        self.int_yaw = 0.0
        self._primed = self._dv_primed = False  # the Gamma filters move together; dv/dt has its own
        self._lead_u.reset()
        self._lead_r.reset()

    def update(
        self,
        dt_s: float,
        own: VesselState,
        leader: VesselState,
        geom: Geometry,
        dist: Disturbance = NO_DISTURBANCE,
    ) -> tuple[Command, ControllerStatus]:
        if not (isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        # Every input field finite: a sum is finite only if every term is (NaN and inf propagate).
        # When it is not (or finite terms overflowed it) the field-by-field check decides and names.
        try:
            finite = isfinite(
                own.x_m + own.y_m + own.psi_rad + own.u_ms + own.v_ms + own.r_rads
                + leader.x_m + leader.y_m + leader.psi_rad + leader.u_ms + leader.v_ms + leader.r_rads
                + geom.dist_m + geom.angle_rad + geom.dist_rate_ms + geom.angle_rate_rads
                + dist.du_n + dist.dv_n + dist.dr_nm
            )
        except (ArithmeticError, TypeError):
            finite = False
        if not finite:
            _check_finite(own, leader, geom, dist)
        try:
            out = self._step(dt_s, own, leader, geom, dist)
        except (OverflowError, ZeroDivisionError, ValueError):
            # ValueError: math domain error from cos/remainder of an overflowed angle sum
            out = None
        if out is None:
            # A finite but extreme input overflowed somewhere: fail safe, never emit NaN/inf.
            self.reset()
            return Command(0.0, 0.0), self._fault_status(own, leader, geom)
        return out

    # ------------------------------------------------------------------------------------
    def _step(self, dt, own, leader, geom, dist):
        """One tick; None when a result is not finite (nothing is then stored)."""
        u, v, r = own.u_ms, own.v_ms, own.r_rads
        e_x, e_y, e_psi, dist_m, angle_rad, vx, vy, vp, g_u, g_v, g_r = self._virtual_velocity(dt, own, leader, geom)
        if self._cp_rate:
            # Lateral row at the control point: v_F + d r_F = Gamma_v + d r_F  (Gamma_v holds -d r_F)
            lim = self._yr_max
            r_ref = r + (g_v - v) / self._d_m
            r_ref = -lim if r_ref < -lim else (lim if r_ref > lim else r_ref)  # limits.clamp
        else:
            r_ref = g_r
        if self._primed:  # dirty derivatives of Gamma_u, Gamma_v, r_ref (derivative.DirtyDerivative)
            tau_dt = self._deriv_tau_s + dt
            g_u_dot = (g_u - self._z_gu) / tau_dt
            self._z_gu += dt * g_u_dot
            g_v_dot = (g_v - self._z_gv) / tau_dt
            self._z_gv += dt * g_v_dot
            r_ref_dot = (r_ref - self._z_gr) / tau_dt
            self._z_gr += dt * r_ref_dot
        else:
            self._z_gu, self._z_gv, self._z_gr, self._primed = g_u, g_v, r_ref, True
            g_u_dot = g_v_dot = r_ref_dot = 0.0
        if self._dist_ff:
            d_u, d_v, d_r = dist.du_n, dist.dv_n, dist.dr_nm
            if self._dv_primed:  # backward difference (tau = 0)
                d_v_dot = (d_v - self._z_dv) / dt
                self._z_dv += dt * d_v_dot
            else:
                self._z_dv, self._dv_primed, d_v_dot = d_v, True, 0.0
        else:
            d_u = d_v = d_r = d_v_dot = 0.0
        if self._smc:
            tau_u_unsat, s_surge, int_u = self._surge_smc(dt, u, v, r, g_u, g_u_dot, d_u)
        else:
            tau_u_unsat, s_surge, int_u = self._surge_backstepping(u, v, r, g_u, g_u_dot)
        if self._lead_u_on:
            tau_u_unsat = self._lead_u.update(tau_u_unsat, dt)  # thruster-lag compensation (ACT_LAG_U_S)
        lim = self._tau_u_max_n
        tau_u = -lim if tau_u_unsat < -lim else (lim if tau_u_unsat > lim else tau_u_unsat)  # limits.clamp
        if not self._smc:
            tau_r_unsat, s_yaw, int_r = self._yaw_backstepping(u, v, r, r_ref, r_ref_dot)
        elif self._cp_rate:
            tau_r_unsat, s_yaw, int_r = self._yaw_rate_smc(dt, u, v, r, r_ref, r_ref_dot, d_r)
        else:
            tau_r_unsat, s_yaw, int_r = self._sway_yaw_smc(dt, u, v, r, tau_u, g_v, g_v_dot, d_u, d_v, d_v_dot, d_r)
        if self._lead_r_on:
            tau_r_unsat = self._lead_r.update(tau_r_unsat, dt)  # thruster-lag compensation (ACT_LAG_R_S)
        lim = self._tau_r_max_nm
        tau_r = -lim if tau_r_unsat < -lim else (lim if tau_r_unsat > lim else tau_r_unsat)
        # x - x is 0 for a finite x and NaN for inf or NaN: one test for all seven
        if (tau_u - tau_u) + (tau_r - tau_r) + (vx - vx) + (vy - vy) + (vp - vp) + (int_u - int_u) + (int_r - int_r):
            return None
        self.v_x, self.v_y, self.v_psi = vx, vy, vp
        self.int_surge, self.int_yaw = int_u, int_r
        status = _new_status(ControllerStatus, (  # = ControllerStatus(...) without the Python-level __new__
            e_x, e_y, e_psi, dist_m, angle_rad, vx, vy, vp, g_u, g_v, g_r, g_u_dot, g_v_dot, r_ref, s_surge, s_yaw,
            int_u, int_r, tau_u_unsat, tau_r_unsat, tau_u, tau_r, tau_u != tau_u_unsat, tau_r != tau_r_unsat, False,
        ))
        return Command(tau_u, tau_r), status

    def _virtual_velocity(self, dt, own, leader, geom):
        """Formation errors (2)-(10) (geometry.formation_errors); shunting states (16) and the
        virtual velocities (17), or the raw errors and (12); Gamma_u clamped."""
        # (at most three names an assignment: more build a tuple at run time)
        d, l_d, phi_d = self._d_m, geom.dist_m, geom.angle_rad
        psi_f, psi_l = own.psi_rad, leader.psi_rad
        c, s = cos(psi_f), sin(psi_f)
        lx = leader.x_m - (own.x_m + d * c)  # (4), with P of (2)
        ly = leader.y_m - (own.y_m + d * s)
        a = phi_d + psi_l
        ldx, ldy = -l_d * cos(a), -l_d * sin(a)  # (6)
        dx, dy = lx - ldx, ly - ldy  # slot - P in NED
        e_x = c * dx + s * dy  # (8): R^T(psi_F) [l - l_d]
        e_y = -s * dx + c * dy
        e_psi = remainder(psi_l - psi_f, TWO_PI)  # wrapped to (-pi, pi] (geometry.wrap_pi)
        if e_psi == -pi:
            e_psi = pi
        b = phi_d + e_psi
        cb, sb = cos(b), sin(b)
        l_dot, l_phi_dot = geom.dist_rate_ms, l_d * geom.angle_rate_rads
        mu1, mu2 = l_dot * cb - l_phi_dot * sb, l_dot * sb + l_phi_dot * cb  # (10)
        dist_m = hypot(lx, ly)
        angle_rad = remainder(atan2(-ly, -lx) - psi_l, TWO_PI)
        if angle_rad == -pi:
            angle_rad = pi
        if self._bio:  # (16), then (17) (virtual_velocity.bioinspired_velocity)
            shunt = self._shunt
            vx = shunt(self.v_x, e_x, self._sh_a1, self._sh_b1, self._sh_d1, dt)
            vy = shunt(self.v_y, e_y, self._sh_a2, self._sh_b2, self._sh_d2, dt)
            vp = shunt(self.v_psi, e_psi, self._sh_a3, self._sh_b3, self._sh_d3, dt)
            # the heading error of the feed-forward terms: e_psi (GEOMETRY), or as printed V_psi,
            # except in the lever term of Gamma_u; cos(phi_d + e_psi) is cb
            if self._ff_geometry:
                ff_v, c_lever_v = e_psi, cb
            else:
                ff_v, c_lever_v = vp, cos(phi_d + vp)
        else:  # (12) (virtual_velocity.backstepping_velocity): the raw errors, e_psi in every term
            vx, vy, vp = e_x, e_y, e_psi
            ff_v, c_lever_v = e_psi, cb
        r_f, r_l = own.r_rads, leader.r_rads
        u_l, v_l = leader.u_ms, leader.v_ms
        cv, sv, lr = cos(ff_v), sin(ff_v), l_d * r_l
        g_u = self._k_u * vx + u_l * cv - v_l * sv + vy * r_f - lr * sb + mu1  # sb = sin(phi_d + e_psi)
        g_v = self._k_v * vy - vx * r_f + u_l * sv + self._vl_sign * v_l * cv - d * r_f + lr * c_lever_v + mu2
        g_r = r_l + self._k3 * vp
        lo, hi = self._u_ref_min_ms, self._u_ref_max_ms
        g_u = lo if lo > g_u else g_u  # min(max(g_u, lo), hi), NaN kept as max/min keep it
        g_u = hi if hi < g_u else g_u
        return e_x, e_y, e_psi, dist_m, angle_rad, vx, vy, vp, g_u, g_v, g_r

    # --- surge channel: returns (tau_u unsaturated, s1 or nan, new surge integral) --------
    def _surge_smc(self, dt, u, v, r, g_u, g_u_dot, d_u):
        """SMC (18)-(22) (sliding_mode.surge_smc) with conditional integration."""
        m11, m22, _, d11, _, _ = self.hull
        lam1, integral = self._lam1, self.int_surge
        e_u = u - g_u
        inc_u = e_u * dt
        s1 = e_u + lam1 * (integral + inc_u)  # (18)
        tau_eq = m11 * g_u_dot - self._lam1_m11 * e_u - m22 * v * r + d11 * u - d_u  # (20)
        if self._sat:  # limits.switch
            q = s1 / self._phi1
            sw = -1.0 if q < -1.0 else (1.0 if q > 1.0 else q)
        else:
            sw = 1.0 if s1 > 0.0 else (-1.0 if s1 < 0.0 else 0.0)
        tau = tau_eq + -self._eta1 * sw  # (21), (22)
        # limits.integrate_conditionally, d tau_u / d int = -eta1 lam1 sw'(s1) <= 0: frozen while
        # saturated and the increment would push further into saturation
        if abs(tau) > self._tau_u_max_n and copysign(1.0, tau) * -1.0 * inc_u > 0.0:
            return tau, s1, integral
        return tau, s1, integral + inc_u

    def _surge_backstepping(self, u, v, r, g_u, g_u_dot):
        """(31) (backstepping.backstepping_surge)."""
        tau = self.hull.m11 * (-self._k6 * (u - g_u) - self._m22_over_m11 * v * r + self._d11_over_m11 * u + g_u_dot)
        return tau, nan, self.int_surge

    # --- yaw channel: returns (tau_r unsaturated, s2 / s_r or nan, new yaw integral) -------
    def _sway_yaw_smc(self, dt, u, v, r, tau_u, g_v, g_v_dot, d_u, d_v, d_v_dot, d_r):
        """The printed sway SMC (23)-(30) (sliding_mode.sway_yaw_smc) with conditional integration."""
        m11, m22, m33, d11, d22, d33 = self.hull
        two_lam2, lam2_sq, integral = self._two_lam2, self._lam2_sq, self.int_yaw
        u_dot = (m22 * v * r - d11 * u + tau_u + d_u) / m11  # surge row of (1)
        e_v = v - g_v
        inc_r = e_v * dt
        v_dot = (-m11 * u * r - d22 * v + d_v) / m22  # sway row of (1)
        e_v_dot = v_dot - g_v_dot  # (25)
        s2 = e_v_dot + two_lam2 * e_v + lam2_sq * (integral + inc_r)  # (23)
        u_f = u if u > self._uf_min_ms else self._uf_min_ms  # floor on the 1/u_F terms
        gain = self._m22_m33 / (m11 * u_f)
        bracket = self._d22_m22 * v_dot - d_v_dot / m22 + self._kv * g_v_dot - two_lam2 * e_v_dot - lam2_sq * e_v
        tau_eq = -gain * bracket - m33 * u_dot * r / u_f - self._m11_m22 * u * v + d33 * r - d_r  # (28)
        if self._sat:
            q = s2 / self._phi2
            sw = -1.0 if q < -1.0 else (1.0 if q > 1.0 else q)
        else:
            sw = 1.0 if s2 > 0.0 else (-1.0 if s2 < 0.0 else 0.0)
        sw2 = self._sw2_sign
        tau = tau_eq + sw2 * gain * self._eta2 * sw  # (29), (30)
        if abs(tau) > self._tau_r_max_nm and copysign(1.0, tau) * sw2 * inc_r > 0.0:
            return tau, s2, integral
        return tau, s2, integral + inc_r

    def _yaw_rate_smc(self, dt, u, v, r, r_ref, r_ref_dot, d_r):
        """The cp_rate yaw-rate loop (sliding_mode.yaw_rate_smc) with conditional integration."""
        m11, m22, m33, _, _, d33 = self.hull
        lam, integral = self._yr_lam, self.int_yaw
        e_r = r - r_ref
        inc_r = e_r * dt
        s_r = e_r + lam * (integral + inc_r)
        if self._sat:
            q = s_r / self._yr_phi
            sw = -1.0 if q < -1.0 else (1.0 if q > 1.0 else q)
        else:
            sw = 1.0 if s_r > 0.0 else (-1.0 if s_r < 0.0 else 0.0)
        tau = m33 * (r_ref_dot - lam * e_r) - self._m11_m22 * u * v + d33 * r - d_r - self._yr_eta * sw
        if abs(tau) > self._tau_r_max_nm and copysign(1.0, tau) * -1.0 * inc_r > 0.0:
            return tau, s_r, integral
        return tau, s_r, integral + inc_r

    def _yaw_backstepping(self, u, v, r, r_ref, r_ref_dot):
        """(32) (backstepping.backstepping_yaw) with r_alpha = r_ref."""
        tau = self.hull.m33 * (-self._k7 * (r - r_ref) - self._m11_m22_over_m33 * u * v + self._d33_over_m33 * r
                               + r_ref_dot)
        return tau, nan, self.int_yaw

    def idle_status(self) -> ControllerStatus:
        """The status of a tick the controller did not run (no leader yet): zero command."""
        return ControllerStatus(*([nan] * 20), 0.0, 0.0, False, False, False)

    def _fault_status(self, own, leader, geom) -> ControllerStatus:
        return ControllerStatus(*([nan] * 20), 0.0, 0.0, False, False, True)
