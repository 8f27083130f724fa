"""Derivative estimates of the virtual velocities (dGamma_u/dt, dGamma_v/dt, ...).

The paper does not say how Gamma-dot is obtained. Method: a dirty derivative
tau s / (tau s + 1) discretised by backward Euler at the control period T,

    y_k = (x_k - z_{k-1}) / (tau + T),   z_k = z_{k-1} + T y_k,

which is the plain backward difference (x_k - x_{k-1}) / T when tau = 0. The first sample
initialises z to x (no start-up kick): y_0 = 0.
"""

from __future__ import annotations


class DirtyDerivative:
    __slots__ = ("tau_s", "_z", "_primed")

    def __init__(self, tau_s: float) -> None:
        self.tau_s = tau_s
        self._z = 0.0
        self._primed = False

    def reset(self) -> None:
        self._primed = False

    def update(self, x: float, dt_s: float) -> float:
        if not self._primed or dt_s <= 0.0:
            self._z = x
            self._primed = True
            return 0.0
        y = (x - self._z) / (self.tau_s + dt_s)
        self._z += dt_s * y
        return y
