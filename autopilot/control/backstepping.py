"""Backstepping dynamic controller (the paper's baseline), eqs. (31)-(32)."""

from __future__ import annotations

from .sliding_mode import HullModel


def backstepping_surge(hull: HullModel, u: float, v: float, r: float, u_a: float, u_a_dot: float, k6: float) -> float:
    """eq. (31): tau_u = m11 (-k6 (u - u_a) - (m22/m11) v r + (d11/m11) u + du_a/dt)."""
    return hull.m11 * (-k6 * (u - u_a) - (hull.m22 / hull.m11) * v * r + (hull.d11 / hull.m11) * u + u_a_dot)


def backstepping_yaw(hull: HullModel, u: float, v: float, r: float, r_a: float, r_a_dot: float, k7: float) -> float:
    """eq. (32): tau_r = m33 (-k7 (r - r_a) - ((m11 - m22)/m33) u v + (d33/m33) r + dr_a/dt)."""
    return hull.m33 * (
        -k7 * (r - r_a) - ((hull.m11 - hull.m22) / hull.m33) * u * v + (hull.d33 / hull.m33) * r + r_a_dot
    )
