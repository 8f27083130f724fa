"""Virtual velocity laws: backstepping (12) and bioinspired (17).

Both return (Gamma_u, Gamma_v, Gamma_r): the surge, sway and yaw-rate velocities the follower
should have so that the control point P converges to its slot. With raw errors this is (12);
with the shunting outputs V in place of the errors it is (17), printed with the mix of V_psi and
e_psi kept exactly as in the paper.

``vl_sign`` is the disputed sign of the v_L cos term: +1 as the derivation from (9) gives,
-1 as printed (CONTROL_LAW.md).
"""

from __future__ import annotations

import math

from .geometry import FormationErrors, Geometry, VesselState


def backstepping_velocity(
    err: FormationErrors,
    leader: VesselState,
    r_f: float,
    geom: Geometry,
    offset_m: float,
    k1: float,
    k2: float,
    k3: float,
    vl_sign: int,
) -> tuple[float, float, float]:
    """eq. (12)."""
    ep = err.e_psi_rad
    lever = geom.angle_rad + ep
    ce, se = math.cos(ep), math.sin(ep)
    u_d = (
        k1 * err.e_x_m + leader.u_ms * ce - leader.v_ms * se + err.e_y_m * r_f
        - geom.dist_m * leader.r_rads * math.sin(lever) + err.mu1_ms
    )
    v_d = (
        k2 * err.e_y_m - err.e_x_m * r_f + leader.u_ms * se + vl_sign * leader.v_ms * ce
        - offset_m * r_f + geom.dist_m * leader.r_rads * math.cos(lever) + err.mu2_ms
    )
    r_d = leader.r_rads + k3 * ep
    return u_d, v_d, r_d


def bioinspired_velocity(
    err: FormationErrors,
    vx: float,
    vy: float,
    vpsi: float,
    leader: VesselState,
    r_f: float,
    geom: Geometry,
    offset_m: float,
    k: float,
    k3: float,
    vl_sign: int,
    ff_psi_rad: float | None = None,
) -> tuple[float, float, float]:
    """eq. (17). ``ff_psi_rad`` None: as printed, the lever term of Gamma_u uses e_psi, the
    leader-velocity rotation and the lever term of Gamma_v use V_psi. Otherwise every
    feed-forward term uses ff_psi_rad (FeedForward.GEOMETRY passes e_psi); the feedback terms
    k V_x, k V_y and Gamma_r = r_L + k3 V_psi are the bioinspired ones either way."""
    ff_u = err.e_psi_rad if ff_psi_rad is None else ff_psi_rad
    ff_v = vpsi if ff_psi_rad is None else ff_psi_rad
    cv, sv = math.cos(ff_v), math.sin(ff_v)
    g_u = (
        k * vx + leader.u_ms * cv - leader.v_ms * sv + vy * r_f
        - geom.dist_m * leader.r_rads * math.sin(geom.angle_rad + ff_u) + err.mu1_ms
    )
    g_v = (
        k * vy - vx * r_f + leader.u_ms * sv + vl_sign * leader.v_ms * cv - offset_m * r_f
        + geom.dist_m * leader.r_rads * math.cos(geom.angle_rad + ff_v) + err.mu2_ms
    )
    g_r = leader.r_rads + k3 * vpsi
    return g_u, g_v, g_r
