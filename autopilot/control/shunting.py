"""Grossberg shunting model, eqs. (14)-(16).

    dV/dt = -A V + (B - V) f(e) - (D + V) g(e),   f(e) = max(e, 0), g(e) = max(-e, 0)

For any input V stays in [-D, B]. Discretisation over one control period T with e held (ZOH):
see ``ShuntDisc`` in params.py. EXACT is the default: it is the true solution of (14) for a
held input and keeps V in [-D, B] for any T; EULER is kept for comparison.
"""

from __future__ import annotations

from math import exp, isfinite

from .params import ShuntDisc


def shunting_rate(v: float, e: float, a: float, b: float, d: float) -> float:
    """eq. (14): dV/dt."""
    f = e if e > 0.0 else 0.0  # (15)
    g = -e if e < 0.0 else 0.0
    return -a * v + (b - v) * f - (d + v) * g


def shunting_step(
    v: float, e: float, a: float, b: float, d: float, dt_s: float, method: ShuntDisc
) -> float:
    """Advance V by dt_s with e held constant."""
    step = shunting_step_exact if method == ShuntDisc.EXACT else shunting_step_euler
    return step(v, e, a, b, d, dt_s)


def shunting_step_exact(v: float, e: float, a: float, b: float, d: float, dt_s: float) -> float:
    """ShuntDisc.EXACT: the solution of (14) over dt_s for e held (the controller binds it once)."""
    f = e if e > 0.0 else 0.0  # (15)
    g = -e if e < 0.0 else 0.0
    rate = a + f + g  # total decay rate, >= 0
    if rate <= 0.0:
        return v  # A = 0 and e = 0: dV/dt = 0
    v_inf = (b * f - d * g) / rate  # in [-D, B]
    if not isfinite(v_inf):  # b*f overflowed for |e| ~ 1e308: same value, other rounding
        v_inf = b * (f / rate) - d * (g / rate)
    return v_inf + (v - v_inf) * exp(-rate * dt_s)


def shunting_step_euler(v: float, e: float, a: float, b: float, d: float, dt_s: float) -> float:
    """ShuntDisc.EULER: one forward-Euler step of (14), clipped to [-D, B]."""
    f = e if e > 0.0 else 0.0  # (15)
    g = -e if e < 0.0 else 0.0
    nxt = v + dt_s * (-a * v + (b - v) * f - (d + v) * g)
    return min(max(nxt, -d), b)
