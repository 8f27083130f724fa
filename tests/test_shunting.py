"""Grossberg shunting model, eqs. (14)-(16): boundedness, fixed point, and agreement with a fine
numerical integration of the ODE written out independently here."""

from __future__ import annotations

import math

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from autopilot.control.params import ShuntDisc
from autopilot.control.shunting import shunting_rate, shunting_step

SLACK = 1e-9


def ode(v: float, e: float, a: float, b: float, d: float) -> float:
    """eq. (14) written from CONTROL_LAW.md: -A V + (B - V) max(e, 0) - (D + V) max(-e, 0)."""
    return -a * v + (b - v) * max(e, 0.0) - (d + v) * max(-e, 0.0)


def rk4(v, e, a, b, d, t, n):
    h = t / n
    for _ in range(n):
        k1 = ode(v, e, a, b, d)
        k2 = ode(v + 0.5 * h * k1, e, a, b, d)
        k3 = ode(v + 0.5 * h * k2, e, a, b, d)
        k4 = ode(v + h * k3, e, a, b, d)
        v += (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return v


def euler(v, e, a, b, d, t, n):
    h = t / n
    for _ in range(n):
        v += h * ode(v, e, a, b, d)
    return v


gain = st.floats(0.0, 1000.0, allow_nan=False)
bound = st.floats(0.0, 1000.0, allow_nan=False)
step = st.floats(1e-6, 1.0, exclude_min=False, allow_nan=False)
err = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([1e6, -1e6, 0.0, 1e-300, -1e-300, 5e-324, 1e3, -1e3]),
)


@st.composite
def shunt_case(draw):
    a, b, d = draw(gain), draw(bound), draw(bound)
    v0 = draw(st.floats(-d, b, allow_nan=False)) if b + d > 0 else 0.0
    errors = draw(st.lists(err, min_size=1, max_size=30))
    dts = draw(st.lists(step, min_size=len(errors), max_size=len(errors)))
    return a, b, d, v0, errors, dts


@pytest.mark.parametrize("method", [ShuntDisc.EXACT, ShuntDisc.EULER], ids=["EXACT", "EULER"])
@settings(max_examples=200, deadline=None)
@given(case=shunt_case())
def test_v_stays_in_bounds(method, case):
    a, b, d, v, errors, dts = case
    for e, dt in zip(errors, dts):
        v = shunting_step(v, e, a, b, d, dt, method)
        assert math.isfinite(v)
        assert -d - SLACK <= v <= b + SLACK, (v, e, dt)


@pytest.mark.parametrize("method", [ShuntDisc.EXACT, ShuntDisc.EULER], ids=["EXACT", "EULER"])
@settings(max_examples=200, deadline=None)
@given(a=gain, b=bound, d=bound, dt=step, frac=st.floats(0.0, 1.0),
       e=st.floats(allow_nan=False, allow_infinity=False))
@example(a=4.0, b=6.0, d=6.0, dt=0.01, frac=0.5, e=1e308)  # paper gains, a huge but finite error
def test_v_stays_in_bounds_for_any_finite_error(method, a, b, d, dt, frac, e):
    """The docstring promises [-D, B] 'for any input'; that includes the whole finite range."""
    v0 = min(max(-d + frac * (b + d), -d), b)
    v = shunting_step(v0, e, a, b, d, dt, method)
    assert math.isfinite(v)
    assert -d - SLACK <= v <= b + SLACK


@pytest.mark.parametrize("e", [1e308, -1e308, 1.7976931348623157e308, -1.7976931348623157e308])
def test_exact_step_extreme_finite_error_stays_bounded(e):
    # With e held constant the solution tends to B e/(A+e) -> B (or -D): V must stay in [-6, 6].
    v = shunting_step(0.0, e, 4.0, 6.0, 6.0, 0.01, ShuntDisc.EXACT)
    assert math.isfinite(v), v
    assert -6.0 - SLACK <= v <= 6.0 + SLACK


@pytest.mark.parametrize("a, b, d, e", [(4.0, 6.0, 6.0, 2.0), (8.0, 10.0, 10.0, 0.5), (4.0, 5.0, 3.0, 100.0),
                                        (0.0, 5.0, 5.0, 3.0), (1.0, 2.0, 7.0, 1e6)])
@pytest.mark.parametrize("dt", [0.001, 0.1, 1.0])
def test_exact_converges_to_fixed_point(a, b, d, e, dt):
    # With constant e > 0: 0 = -A V + (B - V) e  ->  V* = B e / (A + e)
    expected = b * e / (a + e)
    v = -d
    for _ in range(int(round(60.0 / dt))):
        v = shunting_step(v, e, a, b, d, dt, ShuntDisc.EXACT)
    assert v == pytest.approx(expected, rel=1e-9, abs=1e-12)
    # and the mirror: constant -e -> V* = -D e / (A + e)
    v = b
    for _ in range(int(round(60.0 / dt))):
        v = shunting_step(v, -e, a, b, d, dt, ShuntDisc.EXACT)
    assert v == pytest.approx(-d * e / (a + e), rel=1e-9, abs=1e-12)


def test_zero_error_decays_passively():
    # e = 0: dV/dt = -A V -> V(t) = V0 exp(-A t)
    v = shunting_step(3.0, 0.0, 4.0, 6.0, 6.0, 0.25, ShuntDisc.EXACT)
    assert v == pytest.approx(3.0 * math.exp(-1.0), rel=1e-12)
    # A = 0 and e = 0: V is constant
    assert shunting_step(2.5, 0.0, 0.0, 6.0, 6.0, 0.5, ShuntDisc.EXACT) == 2.5


EXACT_CASES = [
    # (v0, e, A, B, D, dt)
    (0.0, 2.0, 4.0, 6.0, 6.0, 0.1),
    (0.0, -3.0, 4.0, 5.0, 5.0, 0.5),
    (5.0, -0.7, 8.0, 6.0, 6.0, 1.0),
    (-4.0, 10.0, 1.0, 10.0, 10.0, 0.05),
    (1.0, 0.0, 4.0, 6.0, 6.0, 0.3),
    (2.0, 1.5, 0.0, 3.0, 9.0, 0.8),
    (-1.0, 0.2, 0.5, 2.0, 4.0, 1.0),
]


@pytest.mark.parametrize("v0, e, a, b, d, dt", EXACT_CASES)
def test_exact_step_matches_fine_rk4(v0, e, a, b, d, dt):
    ref = rk4(v0, e, a, b, d, dt, 4000)
    assert shunting_step(v0, e, a, b, d, dt, ShuntDisc.EXACT) == pytest.approx(ref, abs=1e-10)


@pytest.mark.parametrize("v0, e, a, b, d, dt", EXACT_CASES[:4])
def test_exact_step_matches_fine_euler(v0, e, a, b, d, dt):
    ref = euler(v0, e, a, b, d, dt, 100_000)
    assert shunting_step(v0, e, a, b, d, dt, ShuntDisc.EXACT) == pytest.approx(ref, abs=1e-4)


@pytest.mark.parametrize("v0, e, a, b, d", [(0.0, 2.0, 4.0, 6.0, 6.0), (1.0, -1.0, 4.0, 5.0, 5.0)])
def test_euler_is_first_order_and_converges_to_exact(v0, e, a, b, d):
    # many small EULER steps of shunting_step itself approach the one-step EXACT solution
    t = 0.5
    exact = shunting_step(v0, e, a, b, d, t, ShuntDisc.EXACT)
    errs = []
    for n in (100, 200, 400):
        v = v0
        for _ in range(n):
            v = shunting_step(v, e, a, b, d, t / n, ShuntDisc.EULER)
        errs.append(abs(v - exact))
    assert errs[2] < 1e-2
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.1)
    assert errs[1] / errs[2] == pytest.approx(2.0, rel=0.1)


def test_euler_single_step_by_hand():
    # V=1, e=2, A=4, B=6, D=6, T=0.1: rate = -4 + (6-1)*2 = 6 -> V = 1.6
    assert shunting_step(1.0, 2.0, 4.0, 6.0, 6.0, 0.1, ShuntDisc.EULER) == pytest.approx(1.6, abs=1e-12)
    # V=0, e=-100, T=1: Euler overshoots to -600 -> clipped to -D = -6
    assert shunting_step(0.0, -100.0, 4.0, 6.0, 6.0, 1.0, ShuntDisc.EULER) == -6.0
    # V=0, e=+100, T=1 -> clipped to +B
    assert shunting_step(0.0, 100.0, 4.0, 6.0, 5.0, 1.0, ShuntDisc.EULER) == 6.0


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-1e3, 1e3), e=st.floats(-1e6, 1e6), a=gain, b=bound, d=bound)
def test_shunting_rate_matches_eq14(v, e, a, b, d):
    assert shunting_rate(v, e, a, b, d) == pytest.approx(ode(v, e, a, b, d), rel=1e-12, abs=1e-9)


def test_shunting_rate_by_hand():
    # e > 0: -4*1 + (6-1)*2 = 6 ; e < 0: -4*1 - (6+1)*2 = -18 ; e = 0: -4
    assert shunting_rate(1.0, 2.0, 4.0, 6.0, 6.0) == pytest.approx(6.0)
    assert shunting_rate(1.0, -2.0, 4.0, 6.0, 6.0) == pytest.approx(-18.0)
    assert shunting_rate(1.0, 0.0, 4.0, 6.0, 6.0) == pytest.approx(-4.0)
    # at the bounds the input term vanishes: V = B, e > 0 -> only -A B
    assert shunting_rate(6.0, 50.0, 4.0, 6.0, 6.0) == pytest.approx(-24.0)
