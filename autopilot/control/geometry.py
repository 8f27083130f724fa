"""Formation geometry and errors, eqs. (2)-(10).

Frames: earth NED (x north, y east, psi from north, clockwise); body (u surge, v sway, r yaw
rate). The errors are computed directly from (4), (6), (8); the printed (7) has a sign slip and is
not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TWO_PI = 2.0 * math.pi


def wrap_pi(angle_rad: float) -> float:
    """Wrap to (-pi, pi]."""
    a = math.remainder(angle_rad, TWO_PI)  # [-pi, pi]
    return math.pi if a == -math.pi else a


@dataclass(frozen=True, slots=True)
class VesselState:
    """Pose in NED and body-frame velocities of one hull."""

    x_m: float = 0.0
    y_m: float = 0.0
    psi_rad: float = 0.0
    u_ms: float = 0.0
    v_ms: float = 0.0
    r_rads: float = 0.0

    def as_tuple(self) -> tuple[float, float, float, float, float, float]:
        return (self.x_m, self.y_m, self.psi_rad, self.u_ms, self.v_ms, self.r_rads)


@dataclass(frozen=True, slots=True)
class Geometry:
    """Desired slot: distance l_d and angle phi_d of the follower's control point seen from the
    leader, relative to the leader's heading (phi_d = +pi/2 is the leader's starboard side)."""

    dist_m: float
    angle_rad: float
    dist_rate_ms: float = 0.0  # dl_d/dt
    angle_rate_rads: float = 0.0  # dphi_d/dt


@dataclass(frozen=True, slots=True)
class FormationErrors:
    e_x_m: float  # eq. (8), body frame of the follower
    e_y_m: float
    e_psi_rad: float  # psi_L - psi_F, wrapped
    mu1_ms: float  # eq. (10)
    mu2_ms: float
    dist_m: float  # |P - leader|
    angle_rad: float  # bearing of P from the leader, relative to psi_L


def control_point(own: VesselState, offset_m: float) -> tuple[float, float]:
    """eq. (2): P = centre + d (cos psi_F, sin psi_F)."""
    return (own.x_m + offset_m * math.cos(own.psi_rad), own.y_m + offset_m * math.sin(own.psi_rad))


def slot_position(leader: VesselState, geom: Geometry) -> tuple[float, float]:
    """Where P should be: leader + l_d (cos(psi_L + phi_d), sin(psi_L + phi_d)), from (4),(6)."""
    a = leader.psi_rad + geom.angle_rad
    return (leader.x_m + geom.dist_m * math.cos(a), leader.y_m + geom.dist_m * math.sin(a))


def formation_errors(
    own: VesselState, leader: VesselState, geom: Geometry, offset_m: float
) -> FormationErrors:
    xp, yp = control_point(own, offset_m)  # (2)
    lx = leader.x_m - xp  # (4)
    ly = leader.y_m - yp
    a = geom.angle_rad + leader.psi_rad
    ldx = -geom.dist_m * math.cos(a)  # (6)
    ldy = -geom.dist_m * math.sin(a)
    c, s = math.cos(own.psi_rad), math.sin(own.psi_rad)
    dx, dy = lx - ldx, ly - ldy  # slot - P in NED
    e_x = c * dx + s * dy  # (8): R^T(psi_F) [l - l_d]
    e_y = -s * dx + c * dy
    e_psi = wrap_pi(leader.psi_rad - own.psi_rad)
    b = geom.angle_rad + e_psi
    mu1 = geom.dist_rate_ms * math.cos(b) - geom.dist_m * geom.angle_rate_rads * math.sin(b)  # (10)
    mu2 = geom.dist_rate_ms * math.sin(b) + geom.dist_m * geom.angle_rate_rads * math.cos(b)
    dist = math.hypot(lx, ly)
    angle = wrap_pi(math.atan2(-ly, -lx) - leader.psi_rad)
    return FormationErrors(e_x, e_y, e_psi, mu1, mu2, dist, angle)
