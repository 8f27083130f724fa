"""Sliding-mode dynamic controller, eqs. (18)-(30), and the practical yaw-rate loop.

Each function returns the *unsaturated* command plus its sliding surface; limits and
anti-windup are applied by the caller (controller.py) because they need the integral state.

Model (1), used for the equivalent controls:
    m11 du/dt =  m22 v r - d11 u + tau_u + d_u
    m22 dv/dt = -m11 u r - d22 v + d_v
    m33 dr/dt = (m11 - m22) u v - d33 r + tau_r + d_r
"""

from __future__ import annotations

from typing import NamedTuple

from .limits import switch


class HullModel(NamedTuple):
    """The controller's copy of the hull coefficients of eq. (1)."""

    m11: float
    m22: float
    m33: float
    d11: float
    d22: float
    d33: float


class SurgeGains(NamedTuple):
    lam1: float  # 1/s, surface (18)
    eta1: float  # N, switching gain (21)
    phi1: float  # m/s, boundary layer
    boundary_layer: bool  # sat(s/phi) instead of sgn(s)


class SwayGains(NamedTuple):
    lam2: float  # 1/s, surface (23)
    eta2: float  # switching gain (29)
    phi2: float  # boundary layer
    k_v: float  # 1/s, (27)
    kv_sign: int  # +1 printed (28), -1 consistent with (27)
    sw2_sign: int  # -1 printed (29), +1 model derivation
    u_floor: float  # m/s, floor on u_F in the 1/u_F terms
    boundary_layer: bool


class YawRateGains(NamedTuple):
    lam: float  # 1/s
    eta: float  # N.m
    phi: float  # rad/s
    boundary_layer: bool


class SurgeSMC(NamedTuple):
    tau_u_n: float
    s1: float
    e_u_ms: float  # Gamma_eu = u_F - Gamma_u


def surge_smc(
    hull: HullModel,
    u: float,
    v: float,
    r: float,
    gamma_u: float,
    gamma_u_dot: float,
    int_e_u: float,
    g: SurgeGains,
    d_u: float,
) -> SurgeSMC:
    """eqs. (18)-(22). Substituting into (1) gives ds1/dt = -(eta1/m11) sw(s1)."""
    lam1 = g.lam1
    e_u = u - gamma_u
    s1 = e_u + lam1 * int_e_u  # (18)
    tau_eq = hull.m11 * gamma_u_dot - lam1 * hull.m11 * e_u - hull.m22 * v * r + hull.d11 * u - d_u  # (20)
    tau_sw = -g.eta1 * switch(s1, g.phi1, g.boundary_layer)  # (21)
    return SurgeSMC(tau_eq + tau_sw, s1, e_u)  # (22)


class SwaySMC(NamedTuple):
    tau_r_nm: float
    s2: float
    e_v_ms: float  # Gamma_ev = v_F - Gamma_v
    e_v_dot: float
    v_dot: float


def sway_yaw_smc(
    hull: HullModel,
    u: float,
    v: float,
    r: float,
    u_dot: float,
    gamma_v: float,
    gamma_v_dot: float,
    int_e_v: float,
    g: SwayGains,
    d_v: float,
    d_v_dot: float,
    d_r: float,
) -> SwaySMC:
    """eqs. (23)-(30): sway is steered through yaw torque via -m11 u r / m22.

    Derivation (for the signs): d2(Gamma_ev)/dt2 = -(m11/m22)(u_dot r + u r_dot) - (d22/m22) v_dot
    + d_v_dot/m22 - Gamma_v_ddot, with Gamma_v_ddot = -k_v Gamma_v_dot (27). Setting ds2/dt = 0 and
    solving for r_dot gives (28) with "- k_v Gamma_v_dot" in the bracket (kv_sign = -1); the paper
    prints "+" (kv_sign = +1). The reaching term that makes ds2/dt = -eta2 sw(s2) enters tau_r with
    "+" (sw2_sign = +1); the paper prints "-" (sw2_sign = -1).
    """
    m11, m22, m33, _, d22, d33 = hull
    lam2 = g.lam2
    v_dot = (-m11 * u * r - d22 * v + d_v) / m22  # sway row of (1)
    e_v = v - gamma_v
    e_v_dot = v_dot - gamma_v_dot  # (25)
    s2 = e_v_dot + 2.0 * lam2 * e_v + lam2 * lam2 * int_e_v  # (23)
    u_f = u if u > g.u_floor else g.u_floor  # floor on the 1/u_F terms
    gain = m22 * m33 / (m11 * u_f)
    bracket = (
        (d22 / m22) * v_dot - d_v_dot / m22 + g.kv_sign * g.k_v * gamma_v_dot
        - 2.0 * lam2 * e_v_dot - lam2 * lam2 * e_v
    )
    tau_eq = -gain * bracket - m33 * u_dot * r / u_f - (m11 - m22) * u * v + d33 * r - d_r  # (28)
    tau_sw = g.sw2_sign * gain * g.eta2 * switch(s2, g.phi2, g.boundary_layer)  # (29)
    return SwaySMC(tau_eq + tau_sw, s2, e_v, e_v_dot, v_dot)  # (30)


class YawRateSMC(NamedTuple):
    tau_r_nm: float
    s_r: float
    e_r_rads: float


def yaw_rate_smc(
    hull: HullModel,
    u: float,
    v: float,
    r: float,
    r_ref: float,
    r_ref_dot: float,
    int_e_r: float,
    g: YawRateGains,
    d_r: float,
) -> YawRateSMC:
    """Practical yaw channel: track a bounded yaw-rate reference.

    s_r = e_r + lam int(e_r), e_r = r - r_ref. With the yaw row of (1),
    tau_r = m33 (r_ref_dot - lam e_r) - (m11 - m22) u v + d33 r - d_r - eta sw(s_r)
    gives ds_r/dt = -(eta/m33) sw(s_r): the same structure as the surge SMC (18)-(22).
    """
    e_r = r - r_ref
    s_r = e_r + g.lam * int_e_r
    tau = (
        hull.m33 * (r_ref_dot - g.lam * e_r) - (hull.m11 - hull.m22) * u * v + hull.d33 * r - d_r
        - g.eta * switch(s_r, g.phi, g.boundary_layer)
    )
    return YawRateSMC(tau, s_r, e_r)
