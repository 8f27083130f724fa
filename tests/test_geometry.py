"""Formation geometry, eqs. (2)-(10), in NED (x north, y east, psi clockwise from north).

Every expected value below is worked out by hand in the comments (compass directions), not taken
from the code.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control.geometry import (
    Geometry,
    VesselState,
    control_point,
    formation_errors,
    slot_position,
    wrap_pi,
)

PI = math.pi
H = PI / 2
S2 = math.sqrt(0.5)  # cos(pi/4) = sin(pi/4)

LX, LY = 10.0, -20.0  # leader position used by the slot table
LD = 5.0


def circ_diff(a: float, b: float) -> float:
    """Smallest absolute angular distance between a and b (independent of wrap_pi)."""
    return abs(math.atan2(math.sin(a - b), math.cos(a - b)))


# (leader heading, phi_d, expected slot (x north, y east), what it means)
# Offsets of LD = 5 m: N = (+5, 0), E = (0, +5), S = (-5, 0), W = (0, -5).
SLOT_TABLE = [
    # leader heading north (psi_L = 0): ahead is north, starboard is east
    (0.0, 0.0, (15.0, -20.0), "N: ahead -> north"),
    (0.0, +H, (10.0, -15.0), "N: starboard -> east (+y)"),
    (0.0, -H, (10.0, -25.0), "N: port -> west (-y)"),
    (0.0, PI, (5.0, -20.0), "N: astern -> south"),
    # leader heading east (psi_L = pi/2): starboard is south, port is north
    (H, 0.0, (10.0, -15.0), "E: ahead -> east"),
    (H, +H, (5.0, -20.0), "E: starboard -> south"),
    (H, -H, (15.0, -20.0), "E: port -> north"),
    (H, PI, (10.0, -25.0), "E: astern -> west"),
    # leader heading south (psi_L = pi): starboard is west
    (PI, 0.0, (5.0, -20.0), "S: ahead -> south"),
    (PI, +H, (10.0, -25.0), "S: starboard -> west"),
    (PI, -H, (10.0, -15.0), "S: port -> east"),
    (PI, PI, (15.0, -20.0), "S: astern -> north"),
    # leader heading west (psi_L = -pi/2): starboard is north
    (-H, 0.0, (10.0, -25.0), "W: ahead -> west"),
    (-H, +H, (15.0, -20.0), "W: starboard -> north"),
    (-H, -H, (5.0, -20.0), "W: port -> south"),
    (-H, PI, (10.0, -15.0), "W: astern -> east"),
    # leader heading north-east (psi_L = pi/4): starboard is south-east, port north-west
    (PI / 4, 0.0, (10.0 + 5 * S2, -20.0 + 5 * S2), "NE: ahead -> NE"),
    (PI / 4, +H, (10.0 - 5 * S2, -20.0 + 5 * S2), "NE: starboard -> SE"),
    (PI / 4, -H, (10.0 + 5 * S2, -20.0 - 5 * S2), "NE: port -> NW"),
    (PI / 4, PI, (10.0 - 5 * S2, -20.0 - 5 * S2), "NE: astern -> SW"),
    # a heading given unwrapped (north + 2 pi) must behave as north
    (2 * PI, +H, (10.0, -15.0), "N+2pi: starboard -> east"),
]


@pytest.mark.parametrize("psi_l, phi_d, expected, label", SLOT_TABLE, ids=[r[3] for r in SLOT_TABLE])
def test_slot_position_table(psi_l, phi_d, expected, label):
    leader = VesselState(LX, LY, psi_l, 2.0, 0.0, 0.0)
    x, y = slot_position(leader, Geometry(LD, phi_d))
    assert x == pytest.approx(expected[0], abs=1e-9), label
    assert y == pytest.approx(expected[1], abs=1e-9), label


def test_control_point_is_ahead_of_centre():
    # follower at (1, 2) heading east, d = 3: P is 3 m east -> (1, 5)
    assert control_point(VesselState(1.0, 2.0, H), 3.0) == pytest.approx((1.0, 5.0), abs=1e-12)
    # heading south-west (-3 pi/4), d = sqrt(2): P = (1 - 1, 2 - 1)
    assert control_point(VesselState(1.0, 2.0, -3 * PI / 4), math.sqrt(2)) == pytest.approx((0.0, 1.0), abs=1e-12)


def _place_leader_for_slot(slot_xy, psi_l, geom):
    """Leader position such that its slot (definition of CONTROL_LAW.md) is at slot_xy."""
    a = psi_l + geom.angle_rad
    return VesselState(slot_xy[0] - geom.dist_m * math.cos(a), slot_xy[1] - geom.dist_m * math.sin(a), psi_l,
                       1.5, 0.2, 0.05)


# (follower pose (x, y, psi_F), offset d, slot - P in NED (dN, dE), expected (e_x, e_y))
# e = R^T(psi_F) [dN, dE] with R^T = [[cos, sin], [-sin, cos]]:
ERROR_TABLE = [
    # heading east (psi_F = pi/2, cos=0, sin=1), slot 3 m NORTH of P:
    # e_x = 0*3 + 1*0 = 0 ; e_y = -1*3 + 0*0 = -3  (north is to port of an east-heading hull)
    ((0.0, 0.0, H), 2.0, (3.0, 0.0), (0.0, -3.0)),
    # heading north (psi_F = 0), slot 4 m EAST of P: e_x = 0, e_y = +4 (starboard)
    ((0.0, 0.0, 0.0), 1.0, (0.0, 4.0), (0.0, 4.0)),
    # heading north, slot 2 m north, 1 m west: ahead 2, port 1
    ((5.0, 5.0, 0.0), 1.0, (2.0, -1.0), (2.0, -1.0)),
    # heading south (cos=-1, sin=0), slot 2 m NORTH of P: it is behind -> e_x = -2, e_y = 0
    ((0.0, 0.0, PI), 1.0, (2.0, 0.0), (-2.0, 0.0)),
    # heading south, slot 1 m EAST: e_y = -0*0 + (-1)*1 = -1 (east is port of a south-heading hull)
    ((0.0, 0.0, PI), 1.0, (0.0, 1.0), (0.0, -1.0)),
    # heading west (cos=0, sin=-1), slot 3 m EAST: e_x = 0*0 + (-1)*3 = -3 (behind), e_y = 0
    ((0.0, 0.0, -H), 4.0, (0.0, 3.0), (-3.0, 0.0)),
    # heading west, slot 2 m NORTH: e_y = -(-1)*2 + 0 = +2 (north is starboard of a west-heading hull)
    ((0.0, 0.0, -H), 4.0, (2.0, 0.0), (0.0, 2.0)),
    # heading NE (cos=sin=S2), slot (1, 1): e_x = S2 + S2 = sqrt 2, e_y = -S2 + S2 = 0
    ((-3.0, 7.0, PI / 4), 2.5, (1.0, 1.0), (math.sqrt(2), 0.0)),
    # heading NE, slot (1, -1) (north-west = port): e_x = S2 - S2 = 0, e_y = -S2 - S2 = -sqrt 2
    ((-3.0, 7.0, PI / 4), 2.5, (1.0, -1.0), (0.0, -math.sqrt(2))),
]


@pytest.mark.parametrize("pose, d, delta, expected", ERROR_TABLE)
@pytest.mark.parametrize("psi_l, phi_d", [(0.0, H), (1.0, -H), (-2.5, PI), (3.0, 0.3)])
def test_error_rotation_table(pose, d, delta, expected, psi_l, phi_d):
    own = VesselState(*pose, 1.0, 0.0, 0.0)
    px = pose[0] + d * math.cos(pose[2])
    py = pose[1] + d * math.sin(pose[2])
    geom = Geometry(7.0, phi_d)
    leader = _place_leader_for_slot((px + delta[0], py + delta[1]), psi_l, geom)
    err = formation_errors(own, leader, geom, d)
    assert err.e_x_m == pytest.approx(expected[0], abs=1e-9)
    assert err.e_y_m == pytest.approx(expected[1], abs=1e-9)
    # e_psi = psi_L - psi_F wrapped
    assert circ_diff(err.e_psi_rad, psi_l - pose[2]) < 1e-12
    # no geometry rates -> mu = 0
    assert err.mu1_ms == 0.0 and err.mu2_ms == 0.0


@pytest.mark.parametrize("psi", [0.0, H, PI, -H, 0.7, -2.9, 10.0])
@pytest.mark.parametrize("phi_d", [0.0, H, -H, PI, 1.0])
@pytest.mark.parametrize("d", [0.1, 5.0, 20.0])
def test_at_slot_with_equal_headings_all_errors_zero(psi, phi_d, d):
    geom = Geometry(8.0, phi_d)
    leader = VesselState(-40.0, 17.0, psi, 3.0, 0.1, 0.02)
    sx = -40.0 + 8.0 * math.cos(psi + phi_d)
    sy = 17.0 + 8.0 * math.sin(psi + phi_d)
    own = VesselState(sx - d * math.cos(psi), sy - d * math.sin(psi), psi, 2.0, 0.0, 0.0)
    err = formation_errors(own, leader, geom, d)
    assert abs(err.e_x_m) < 1e-9 and abs(err.e_y_m) < 1e-9
    assert abs(err.e_psi_rad) < 1e-12
    assert err.mu1_ms == 0.0 and err.mu2_ms == 0.0
    assert err.dist_m == pytest.approx(8.0, abs=1e-9)
    assert circ_diff(err.angle_rad, phi_d) < 1e-9
    assert -PI < err.angle_rad <= PI


def test_dist_and_angle_off_slot_by_hand():
    # leader at origin heading north; follower heading north with d = 2 at (0, 1) -> P = (2, 1).
    own = VesselState(0.0, 1.0, 0.0)
    leader = VesselState(0.0, 0.0, 0.0)
    err = formation_errors(own, leader, Geometry(5.0, H), 2.0)
    assert err.dist_m == pytest.approx(math.sqrt(5.0), abs=1e-12)
    # bearing of P = (2, 1) from the leader: atan2(east 1, north 2), clockwise from north
    assert err.angle_rad == pytest.approx(math.atan2(1.0, 2.0), abs=1e-12)
    # slot is (0, 5) -> slot - P = (-2, 4); heading north: e = (-2, 4)
    assert (err.e_x_m, err.e_y_m) == pytest.approx((-2.0, 4.0), abs=1e-12)
    # same P, leader heading east: bearing relative to east = atan2(1,2) - pi/2
    err = formation_errors(own, VesselState(0.0, 0.0, H), Geometry(5.0, H), 2.0)
    assert err.angle_rad == pytest.approx(math.atan2(1.0, 2.0) - H, abs=1e-12)


def test_mu_by_hand():
    # eq. (10) with l_d = 4, dl_d = 2, dphi_d = 0.5
    d = 1.0
    # phi_d = pi/2, equal headings (e_psi = 0): mu1 = 2 cos(pi/2) - 4*0.5 sin(pi/2) = -2
    #                                            mu2 = 2 sin(pi/2) + 4*0.5 cos(pi/2) = +2
    geom = Geometry(4.0, H, 2.0, 0.5)
    err = formation_errors(VesselState(0, 0, 0.3), VesselState(10, 10, 0.3), geom, d)
    assert err.mu1_ms == pytest.approx(-2.0, abs=1e-12)
    assert err.mu2_ms == pytest.approx(2.0, abs=1e-12)
    # phi_d = 0, e_psi = psi_L - psi_F = pi/2: same argument pi/2 -> same result
    geom = Geometry(4.0, 0.0, 2.0, 0.5)
    err = formation_errors(VesselState(0, 0, 0.0), VesselState(10, 10, H), geom, d)
    assert err.mu1_ms == pytest.approx(-2.0, abs=1e-12)
    assert err.mu2_ms == pytest.approx(2.0, abs=1e-12)
    # phi_d = 0, e_psi = 0: mu1 = dl_d = 2, mu2 = l_d dphi_d = 2
    err = formation_errors(VesselState(0, 0, 1.0), VesselState(10, 10, 1.0), geom, d)
    assert err.mu1_ms == pytest.approx(2.0, abs=1e-12)
    assert err.mu2_ms == pytest.approx(2.0, abs=1e-12)


finite = st.floats(-1e3, 1e3, allow_nan=False)
angle = st.floats(-20.0, 20.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(xf=finite, yf=finite, psif=angle, xl=finite, yl=finite, psil=angle,
       ld=st.floats(0.0, 100.0), phid=angle, d=st.floats(0.1, 100.0))
def test_errors_are_slot_minus_p_in_body_frame(xf, yf, psif, xl, yl, psil, ld, phid, d):
    own = VesselState(xf, yf, psif)
    leader = VesselState(xl, yl, psil)
    geom = Geometry(ld, phid)
    err = formation_errors(own, leader, geom, d)
    px, py = xf + d * math.cos(psif), yf + d * math.sin(psif)
    sx, sy = xl + ld * math.cos(psil + phid), yl + ld * math.sin(psil + phid)
    # rotate e back to NED: R(psi_F) e = slot - P
    c, s = math.cos(psif), math.sin(psif)
    dn = c * err.e_x_m - s * err.e_y_m
    de = s * err.e_x_m + c * err.e_y_m
    assert dn == pytest.approx(sx - px, abs=1e-8)
    assert de == pytest.approx(sy - py, abs=1e-8)
    assert math.hypot(err.e_x_m, err.e_y_m) == pytest.approx(math.hypot(sx - px, sy - py), abs=1e-8)
    assert err.dist_m == pytest.approx(math.hypot(px - xl, py - yl), abs=1e-8)
    assert -PI < err.e_psi_rad <= PI and circ_diff(err.e_psi_rad, psil - psif) < 1e-9
    assert -PI < err.angle_rad <= PI
    # the angle output points from the leader to P
    if err.dist_m > 1e-6:
        a = psil + err.angle_rad
        assert xl + err.dist_m * math.cos(a) == pytest.approx(px, abs=1e-6)
        assert yl + err.dist_m * math.sin(a) == pytest.approx(py, abs=1e-6)


@settings(max_examples=200, deadline=None)
@given(xl=finite, yl=finite, psil=angle, psif=angle, ld=st.floats(0.5, 100.0), phid=angle,
       d=st.floats(0.1, 100.0))
def test_at_slot_any_heading_position_errors_zero(xl, yl, psil, psif, ld, phid, d):
    leader = VesselState(xl, yl, psil)
    sx, sy = xl + ld * math.cos(psil + phid), yl + ld * math.sin(psil + phid)
    own = VesselState(sx - d * math.cos(psif), sy - d * math.sin(psif), psif)
    err = formation_errors(own, leader, Geometry(ld, phid), d)
    assert abs(err.e_x_m) < 1e-9 and abs(err.e_y_m) < 1e-9
    assert err.dist_m == pytest.approx(ld, abs=1e-9)
    assert circ_diff(err.angle_rad, phid) < 1e-9


# ------------------------------------------------------------------ wrap_pi
WRAP_TABLE = [
    (0.0, 0.0),
    (PI, PI),  # pi stays pi
    (-PI, PI),  # -pi becomes pi (interval is (-pi, pi])
    (3 * PI, PI),
    (-3 * PI, PI),
    (2 * PI, 0.0),
    (-2 * PI, 0.0),
    (H, H),
    (-H, -H),
    (PI + 0.5, -PI + 0.5),
    (-PI - 0.5, PI - 0.5),
    (2 * PI + 1.0, 1.0),
    (-4 * PI - 1.0, -1.0),
]


@pytest.mark.parametrize("x, expected", WRAP_TABLE)
def test_wrap_pi_table(x, expected):
    assert wrap_pi(x) == pytest.approx(expected, abs=1e-12)


def test_wrap_pi_exact_boundaries():
    assert wrap_pi(math.pi) == math.pi
    assert wrap_pi(-math.pi) == math.pi
    assert wrap_pi(3 * math.pi) == math.pi
    assert wrap_pi(-3 * math.pi) == math.pi


@pytest.mark.parametrize("x", [1e6, -1e6, 12345.678, 1e9, 1e15, 1e300, -1e300, 1.7976931348623157e308, 5e-324])
def test_wrap_pi_large_values_in_range(x):
    w = wrap_pi(x)
    assert -PI < w <= PI
    if abs(x) <= 1e6:
        # independent reduction: fmod is exact; agree as angles
        ref = math.fmod(x, 2 * PI)
        assert circ_diff(w, ref) < 1e-9


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e6, 1e6, allow_nan=False))
def test_wrap_pi_property(x):
    w = wrap_pi(x)
    assert -PI < w <= PI
    assert math.cos(w) == pytest.approx(math.cos(x), abs=1e-9)
    assert math.sin(w) == pytest.approx(math.sin(x), abs=1e-9)
    # idempotent
    assert wrap_pi(w) == w
