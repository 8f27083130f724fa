"""Dirty derivative tau s/(tau s + 1), backward Euler (derivative.py)."""

from __future__ import annotations

import cmath
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control.derivative import DirtyDerivative


def test_first_sample_returns_zero():
    for tau in (0.0, 0.3, 5.0):
        d = DirtyDerivative(tau)
        assert d.update(123.4, 0.01) == 0.0  # no start-up kick however large x is


@settings(max_examples=200, deadline=None)
@given(xs=st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=40), dt=st.floats(1e-4, 1.0))
def test_tau_zero_is_backward_difference(xs, dt):
    d = DirtyDerivative(0.0)
    assert d.update(xs[0], dt) == 0.0
    # the internal state z is rebuilt as z + dt*y, so it carries a rounding error of a few ulps of x
    tol = 8 * 2.2e-16 * max(abs(v) for v in xs) / dt + 1e-12
    for prev, x in zip(xs, xs[1:]):
        y = d.update(x, dt)
        assert abs(y - (x - prev) / dt) <= tol + 1e-12 * abs((x - prev) / dt)


def test_tau_zero_variable_step():
    d = DirtyDerivative(0.0)
    d.update(1.0, 0.1)
    assert d.update(2.0, 0.5) == pytest.approx(2.0)  # (2 - 1) / 0.5
    assert d.update(1.0, 0.25) == pytest.approx(-4.0)  # (1 - 2) / 0.25


@pytest.mark.parametrize("tau", [0.0, 0.05, 0.3, 2.0])
@pytest.mark.parametrize("a", [1.5, -4.0, 1e3])
@pytest.mark.parametrize("dt", [0.001, 0.02, 0.1])
def test_ramp_converges_to_slope(tau, a, dt):
    d = DirtyDerivative(tau)
    q = tau / (tau + dt)  # per-step contraction of the error (hand derivation, see below)
    y = d.update(a * 0.0 + 7.0, dt)
    assert y == 0.0
    n = 1
    while True:
        y = d.update(7.0 + a * n * dt, dt)
        # with z_0 = x_0: y_1 = a dt/(tau+dt), and e_k = y_k - a = -a q^k
        expected = a * (1.0 - q ** n)
        assert abs(y - expected) <= 1e-9 * abs(a), (n, y, expected)
        if q ** n < 1e-12:
            break
        n += 1
    assert y == pytest.approx(a, rel=1e-9)


@pytest.mark.parametrize("tau, dt, w", [(0.0, 0.01, 0.2), (0.1, 0.01, 0.2), (0.3, 0.001, 0.3), (0.3, 0.05, 0.1),
                                        (1.0, 0.02, 0.05)])
def test_sine_matches_frequency_response_and_lagged_derivative(tau, dt, w):
    d = DirtyDerivative(tau)
    amp = 2.0
    # discrete transfer function of the backward-Euler dirty derivative:
    # H(z) = (1 - z^-1) / (tau (1 - z^-1) + dt), evaluated at z = e^{j w dt}
    zi = cmath.exp(-1j * w * dt)
    hz = (1 - zi) / (tau * (1 - zi) + dt)
    # low frequency: H ~ j w e^{-j w (tau + dt/2)}  (a pure lag of tau + dt/2)
    lag = tau + dt / 2
    n_settle = int(math.ceil(30 * (tau + dt) / dt))
    t_end = n_settle * dt + 4 * math.pi / w
    n = int(t_end / dt)
    worst_exact = worst_lag = worst_raw = 0.0
    for k in range(n + 1):
        t = k * dt
        y = d.update(amp * math.sin(w * t), dt)
        if k < n_settle:
            continue
        steady = amp * (hz * cmath.exp(1j * w * t)).imag
        worst_exact = max(worst_exact, abs(y - steady))
        worst_lag = max(worst_lag, abs(y - amp * w * math.cos(w * (t - lag))))
        worst_raw = max(worst_raw, abs(y - amp * w * math.cos(w * t)))
    assert worst_exact < 1e-8
    # lag-consistent tolerances: the lagged derivative is second order in w*lag,
    # the raw derivative differs by at most the phase error amp*w*(w*lag)
    assert worst_lag <= amp * w * (w * (tau + dt)) ** 2 + 1e-9
    assert worst_raw <= amp * w * (w * lag) * 1.05 + amp * w * (w * (tau + dt)) ** 2 + 1e-9


def test_reset_and_nonpositive_dt_reprime():
    d = DirtyDerivative(0.0)
    d.update(0.0, 0.1)
    assert d.update(1.0, 0.1) == pytest.approx(10.0)
    d.reset()
    assert d.update(50.0, 0.1) == 0.0  # first sample after reset
    assert d.update(51.0, 0.1) == pytest.approx(10.0)
    assert d.update(99.0, 0.0) == 0.0  # dt <= 0 re-initialises to the sample
    assert d.update(100.0, 0.5) == pytest.approx(2.0)
