"""Actuator limits, switching functions and integral anti-windup."""

from __future__ import annotations

import math


def clamp(x: float, limit: float) -> float:
    """Symmetric saturation |x| <= limit (limit may be inf)."""
    return -limit if x < -limit else (limit if x > limit else x)


def switch(s: float, phi: float, boundary_layer: bool) -> float:
    """sgn(s) as printed in (21),(29), or the boundary layer sat(s/phi)."""
    if boundary_layer:
        q = s / phi
        return -1.0 if q < -1.0 else (1.0 if q > 1.0 else q)
    return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)


def integrate_conditionally(
    integral: float, increment: float, dtau_dint_sign: float, tau_unsat: float, tau_max: float
) -> float:
    """Anti-windup by conditional integration (clamping).

    The integral is frozen while the command is saturated and the increment would push the
    command further into saturation: sign(tau_unsat) == sign(dtau/dI * increment).
    """
    if abs(tau_unsat) > tau_max and math.copysign(1.0, tau_unsat) * dtau_dint_sign * increment > 0.0:
        return integral
    return integral + increment
