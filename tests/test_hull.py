"""Plant: hull model eq. (1) with fixed-step RK4, and the virtual-leader paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control.geometry import wrap_pi
from sitl_plant.physics.environment.paper import NoLoads, PaperDisturbance
from sitl_plant.physics.hull import HULL_PRESETS, HullParams, hull_rhs, rk4_step
from autopilot.paths import Circle, StraightLine, Waypoints

PAPER = HULL_PRESETS["paper"]


def integrate(x0, tau, loads, p, t_end, h):
    n = int(round(t_end / h))
    assert abs(n * h - t_end) < 1e-9
    x = np.array(x0, dtype=float)

    def f(t, xx):
        return hull_rhs(xx, tau, loads(t, xx), p)

    t = 0.0
    for k in range(n):
        x = rk4_step(f, t, x, h)
        t = (k + 1) * h
    return x


# ------------------------------------------------------------------ hull model
def test_presets_match_paper_section5():
    p = PAPER
    assert (p.m11, p.m22, p.m33, p.d11, p.d22, p.d33) == (120e3, 217.9e3, 636e5, 215e2, 117e3, 802e4)
    q = HULL_PRESETS["do-jiang-pan"]
    assert (q.m22, q.d22) == (177.9e3, 147e3)
    assert (q.m11, q.m33, q.d11, q.d33) == (p.m11, p.m33, p.d11, p.d33)


def test_rhs_by_hand():
    # one hull, psi = pi/2 (east), u = 2, v = 0.5, r = 0.1, tau = (1e4, 2e5), w = (100, 200, 300)
    p = HullParams(m11=10.0, m22=20.0, m33=30.0, d11=1.0, d22=2.0, d33=3.0)
    x = np.array([[1.0, 2.0, math.pi / 2, 2.0, 0.5, 0.1]])
    dx = hull_rhs(x, np.array([[1e4, 2e5]]), np.array([[100.0, 200.0, 300.0]]), p)[0]
    # x' = u cos - v sin = -0.5 (heading east: sway to starboard = south);  y' = u sin + v cos = 2
    assert dx[0] == pytest.approx(-0.5, abs=1e-12)
    assert dx[1] == pytest.approx(2.0, abs=1e-12)
    assert dx[2] == pytest.approx(0.1)
    # u' = (20*0.5*0.1 - 1*2 + 1e4 + 100)/10 = (1 - 2 + 10100)/10 = 1009.9
    assert dx[3] == pytest.approx(1009.9)
    # v' = (-10*2*0.1 - 2*0.5 + 200)/20 = (-2 - 1 + 200)/20 = 9.85
    assert dx[4] == pytest.approx(9.85)
    # r' = ((10-20)*2*0.5 - 3*0.1 + 2e5 + 300)/30 = (-10 - 0.3 + 200300)/30
    assert dx[5] == pytest.approx((200300.0 - 10.3) / 30.0)


@settings(max_examples=100, deadline=None)
@given(x=st.floats(-1e4, 1e4), y=st.floats(-1e4, 1e4), psi=st.floats(-100, 100))
def test_stationary_hull_without_input_is_at_rest(x, y, psi):
    for p in HULL_PRESETS.values():
        s = np.array([[x, y, psi, 0.0, 0.0, 0.0]])
        dx = hull_rhs(s, np.zeros((1, 2)), np.zeros((1, 3)), p)
        assert np.array_equal(dx, np.zeros((1, 6)))


def test_rk4_fourth_order_convergence():
    tau = np.array([[1e5, 1e6]])
    loads = PaperDisturbance()
    x0 = np.array([[0.1, 2.0, math.pi / 2, 1.0, 0.2, 0.01]])
    h = 0.2
    ref = integrate(x0, tau, loads, PAPER, 10.0, h / 64)
    errs = [np.max(np.abs(integrate(x0, tau, loads, PAPER, 10.0, hh) - ref)) for hh in (h, h / 2, h / 4)]
    assert errs[0] > 1e-9, "too small to measure an order"
    r1, r2 = errs[0] / errs[1], errs[1] / errs[2]
    assert 12.0 <= r1 <= 20.0, (errs, r1)
    assert 12.0 <= r2 <= 20.0, (errs, r2)


def test_surge_steady_state_and_transient():
    # tau_r = 0, no loads, v = r = 0: sway and yaw stay at rest; m11 u' = -d11 u + tau_u
    # -> u(t) = (tau_u/d11)(1 - exp(-d11 t/m11)), x(t) = (tau_u/d11)(t - (m11/d11)(1 - exp(-d11 t/m11)))
    tau_u = 5e4
    m11, d11 = 120e3, 215e2
    u_inf, T = tau_u / d11, m11 / d11
    for t_end in (10.0, 100.0):
        x = integrate(np.zeros((1, 6)), np.array([[tau_u, 0.0]]), NoLoads(), PAPER, t_end, 0.05)[0]
        assert x[3] == pytest.approx(u_inf * (1 - math.exp(-t_end / T)), rel=1e-8)
        assert x[0] == pytest.approx(u_inf * (t_end - T * (1 - math.exp(-t_end / T))), rel=1e-8)
        assert x[1] == 0.0 and x[2] == 0.0 and x[4] == 0.0 and x[5] == 0.0
    assert x[3] == pytest.approx(tau_u / d11, rel=1e-6)  # steady state after 100 s (~18 time constants)


def test_yaw_steady_state():
    # u = v = 0, tau_r constant: r -> tau_r/d33 (heading grows linearly, position fixed)
    tau_r = 1e6
    x = integrate(np.zeros((1, 6)), np.array([[0.0, tau_r]]), NoLoads(), PAPER, 120.0, 0.1)[0]
    assert x[5] == pytest.approx(tau_r / PAPER.d33, rel=1e-6)
    assert x[0] == 0.0 and x[1] == 0.0 and x[3] == 0.0 and x[4] == 0.0


def test_vectorized_equals_individual():
    rng = np.random.default_rng(1234)
    n = 5
    x0 = np.column_stack([rng.uniform(-50, 50, n), rng.uniform(-50, 50, n), rng.uniform(-3, 3, n),
                          rng.uniform(0, 5, n), rng.uniform(-1, 1, n), rng.uniform(-0.2, 0.2, n)])
    tau = np.column_stack([rng.uniform(-2e5, 2e5, n), rng.uniform(-2e6, 2e6, n)])
    loads = PaperDisturbance()
    together = integrate(x0, tau, loads, PAPER, 5.0, 0.05)
    for i in range(n):
        alone = integrate(x0[i:i + 1], tau[i:i + 1], loads, PAPER, 5.0, 0.05)
        np.testing.assert_allclose(together[i:i + 1], alone, rtol=1e-12, atol=1e-12)



def test_few_hulls_in_floats_give_the_arrays_bits():
    """Under FLOAT_BELOW_HULLS hulls eq. (1) runs in plain floats (hull.py): the same bits as the
    array path, headings far beyond +-pi included (psi is not wrapped in the state)."""
    from sitl_plant.physics import hull as hull_mod

    rng = np.random.default_rng(7)
    for n in (1, 3, hull_mod.FLOAT_BELOW_HULLS - 1):
        x = rng.normal(size=(n, 6)) * [500.0, 500.0, 60.0, 4.0, 1.0, 0.2]
        tau, w = rng.normal(size=(n, 2)) * [2e5, 2e6], rng.normal(size=(n, 3)) * [5e4, 5e4, 5e5]
        floats = hull_rhs(x, tau, w, PAPER)
        n_big = hull_mod.FLOAT_BELOW_HULLS  # the same rows at the top of a fleet that takes the arrays
        big = np.vstack([x, np.zeros((n_big, 6))]), np.vstack([tau, np.zeros((n_big, 2))]), np.vstack([w, np.zeros((n_big, 3))])
        arrays = hull_rhs(*big, PAPER)[:n]
        assert np.array_equal(floats, arrays), n
    x[0, 2], x[-1, 3] = np.inf, np.nan  # a diverging run: nan where the arrays give nan, no exception
    with np.errstate(invalid="ignore"):  # numpy's cos(inf): nan, as before the floats
        got = hull_rhs(x, tau, w, PAPER)
        ref = hull_rhs(np.vstack([x, np.zeros((n_big, 6))]), *big[1:], PAPER)[:n]
    assert np.array_equal(got, ref, equal_nan=True) and np.isnan(got[0, 0]) and np.isnan(got[-1, 0])
    assert HullParams(1.0, 2.0, 3, 4.0, 5.0, 6.0).floats == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
    assert HullParams.stack([PAPER, PAPER]).floats is None  # per-vessel arrays: always the arrays

def test_mixed_fleet_stack_equals_individual_presets():
    hulls = [HULL_PRESETS["paper"], HULL_PRESETS["do-jiang-pan"], HULL_PRESETS["paper"]]
    stacked = HullParams.stack(hulls)
    x0 = np.array([[0, 0, 0.3, 2.0, 0.1, 0.02], [5, 5, -1.0, 3.0, -0.2, 0.0], [1, 2, 3.0, 0.0, 0.0, 0.1]])
    tau = np.array([[1e5, 1e6], [5e4, -1e6], [0.0, 0.0]])
    together = integrate(x0, tau, PaperDisturbance(), stacked, 4.0, 0.05)
    for i, hp in enumerate(hulls):
        alone = integrate(x0[i:i + 1], tau[i:i + 1], PaperDisturbance(), hp, 4.0, 0.05)
        np.testing.assert_allclose(together[i:i + 1], alone, rtol=1e-12, atol=1e-12)
    # the two presets genuinely differ (so the test above can fail)
    a = integrate(x0[1:2], tau[1:2], PaperDisturbance(), HULL_PRESETS["paper"], 4.0, 0.05)
    assert np.max(np.abs(a - together[1:2])) > 1e-3


def test_paper_disturbance_values():
    w = PaperDisturbance()(2.0, np.zeros((3, 6)))
    assert w.shape == (3, 3)
    exp = [4e3 * math.sin(0.4), 4e3 * (1 + 2 * math.sin(0.6)), 8e3]
    for row in w:
        assert row == pytest.approx(exp)
    assert np.all(PaperDisturbance(scale=0.0)(1.0, np.zeros((2, 6))) == 0.0)


# ------------------------------------------------------------------ paths
def test_straight_line():
    line = StraightLine(1.0, 2.0, math.pi / 2, 3.0)  # heading east at 3 m/s
    x, y, psi, u, v, r = line.state(4.0)
    assert (x, y) == pytest.approx((1.0, 14.0), abs=1e-12)
    assert psi == pytest.approx(math.pi / 2) and (u, v, r) == (3.0, 0.0, 0.0)
    # unwrapped input heading is wrapped in the output
    assert StraightLine(0, 0, 2 * math.pi + 0.5, 1.0).state(0.0)[2] == pytest.approx(0.5)


def _fd_check(path, t, dt=1e-4, tol=1e-6):
    x0, y0, *_ = path.state(t - dt)
    x1, y1, *_ = path.state(t + dt)
    _, _, psi, u, v, _ = path.state(t)
    assert v == 0.0
    vx, vy = (x1 - x0) / (2 * dt), (y1 - y0) / (2 * dt)
    assert vx == pytest.approx(u * math.cos(psi), abs=tol)
    assert vy == pytest.approx(u * math.sin(psi), abs=tol)


@pytest.mark.parametrize("psi0", [0.0, math.pi / 4, math.pi / 2, -2.0, math.pi])
@pytest.mark.parametrize("turn", [1, -1])
def test_circle(psi0, turn):
    R, speed = 40.0, 3.0
    c = Circle(5.0, -7.0, psi0, speed, R, turn)
    # centre to starboard (turn +1) or port (turn -1) of the initial heading, by hand:
    side = psi0 + turn * math.pi / 2
    cx, cy = 5.0 + R * math.cos(side), -7.0 + R * math.sin(side)
    s0 = c.state(0.0)
    assert (s0[0], s0[1]) == pytest.approx((5.0, -7.0), abs=1e-9)
    assert s0[2] == pytest.approx(wrap_pi(psi0), abs=1e-12)
    for t in np.linspace(0.0, 200.0, 41):
        x, y, psi, u, v, r = c.state(float(t))
        assert math.hypot(x - cx, y - cy) == pytest.approx(R, abs=1e-9)
        assert r == pytest.approx(turn * speed / R)
        assert u == speed and v == 0.0
        assert -math.pi < psi <= math.pi
        if t > 0:
            _fd_check(c, float(t))
    # heading rate by finite differences of the returned heading
    dt = 0.01
    for t in (0.5, 17.0, 101.3):
        dpsi = wrap_pi(c.state(t + dt)[2] - c.state(t)[2])
        assert dpsi / dt == pytest.approx(turn * speed / R, rel=1e-9)
    # direction: turn +1 (starboard) from north moves east; the vessel drifts to the centre side
    x, y, *_ = c.state(1.0)
    lateral = -(x - 5.0) * math.sin(psi0) + (y + 7.0) * math.cos(psi0)  # body-y of the displacement
    assert lateral * turn > 0


def test_circle_full_period_returns_to_start():
    R, speed = 8.0, 2.0
    c = Circle(0.1, 0.1, math.pi / 4, speed, R, 1)
    period = 2 * math.pi * R / speed
    s = c.state(period)
    assert (s[0], s[1]) == pytest.approx((0.1, 0.1), abs=1e-9)
    assert s[2] == pytest.approx(math.pi / 4, abs=1e-9)
    # half a period: diametrically opposite, heading reversed
    s = c.state(period / 2)
    cx, cy = 0.1 + R * math.cos(3 * math.pi / 4), 0.1 + R * math.sin(3 * math.pi / 4)
    assert (s[0], s[1]) == pytest.approx((2 * cx - 0.1, 2 * cy - 0.1), abs=1e-9)
    assert math.cos(s[2] - (math.pi / 4 + math.pi)) == pytest.approx(1.0, abs=1e-12)


WAYPOINT_SETS = [
    ((0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0)),  # square, starboard turns (N -> E -> S)
    ((0.0, 0.0), (0.0, 80.0), (60.0, 80.0), (60.0, 160.0)),  # port then starboard
    ((0.0, 0.0), (50.0, 10.0), (-20.0, 40.0), (30.0, 90.0), (30.0, 200.0)),  # sharp turns
    ((3.0, -4.0), (40.0, -4.0)),  # one leg
]


@pytest.mark.parametrize("pts", WAYPOINT_SETS)
def test_waypoints_continuous_and_start_at_first_point(pts):
    speed, R, dt = 2.5, 10.0, 0.01
    wp = Waypoints(pts, speed, R)
    s0 = wp.state(0.0)
    assert math.hypot(s0[0] - pts[0][0], s0[1] - pts[0][1]) < 1e-6
    first_heading = math.atan2(pts[1][1] - pts[0][1], pts[1][0] - pts[0][0])
    assert math.cos(s0[2] - first_heading) == pytest.approx(1.0, abs=1e-12)
    # total length of the path: legs minus the corner cuts plus the arcs
    length = 0.0
    heads = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(pts, pts[1:])]
    for a, b in zip(pts, pts[1:]):
        length += math.hypot(b[0] - a[0], b[1] - a[1])
    for h0, h1 in zip(heads, heads[1:]):
        th = abs(wrap_pi(h1 - h0))
        length += R * th - 2 * R * math.tan(th / 2)
    t_end = length / speed + 20.0
    n = int(t_end / dt)
    ts = np.arange(n + 1) * dt
    states = np.array([wp.state(float(t)) for t in ts])
    steps = np.hypot(np.diff(states[:, 0]), np.diff(states[:, 1]))
    assert steps.max() <= speed * dt * 1.01, steps.max()
    assert steps.min() >= speed * dt * 0.99  # constant speed: no stalls or backwards jumps
    # heading continuous, yaw rate never beyond speed / R
    dpsi = np.array([wrap_pi(a) for a in np.diff(states[:, 2])])
    assert np.abs(dpsi).max() <= speed / R * dt * 1.01
    assert np.all(np.abs(states[:, 5]) <= speed / R + 1e-12)
    # finite-difference velocity agrees with (u cos psi, u sin psi)
    vx = np.diff(states[:, 0]) / dt
    vy = np.diff(states[:, 1]) / dt
    mid_psi = states[:-1, 2] + 0.5 * dpsi
    assert np.max(np.abs(vx - speed * np.cos(mid_psi))) < 1e-3
    assert np.max(np.abs(vy - speed * np.sin(mid_psi))) < 1e-3
    # the path goes through the last waypoint (final leg continues straight through it)
    d_last = np.hypot(states[:, 0] - pts[-1][0], states[:, 1] - pts[-1][1]).min()
    assert d_last <= speed * dt
    # and it reaches it at the time given by the path length
    k = int(np.argmin(np.hypot(states[:, 0] - pts[-1][0], states[:, 1] - pts[-1][1])))
    assert ts[k] == pytest.approx(length / speed, abs=2 * dt)
    # on the final leg the heading is the last leg's
    assert math.cos(states[-1, 2] - heads[-1]) == pytest.approx(1.0, abs=1e-9)


def test_waypoints_reject_bad_input():
    with pytest.raises(ValueError):
        Waypoints(((0.0, 0.0),), 1.0, 5.0)
    with pytest.raises(ValueError):
        # 90 degree corner needs 10 m of leg for R = 10; legs are 5 m
        Waypoints(((0.0, 0.0), (5.0, 0.0), (5.0, 5.0)), 1.0, 10.0)
