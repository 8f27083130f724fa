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


class LeadCompensator:
    """Thruster-lag compensation: the lead filter (T s + 1) / (alpha T s + 1) on a command.

    A thruster that follows its command through a first-order lag 1 / (T s + 1) then delivers
    1 / (alpha T s + 1): the same thrust as a lag alpha times shorter (the limits are applied
    after this filter, so the boost is bounded). Backward Euler at the control period:

        y_k = (a y_{k-1} + (T/dt)(x_k - x_{k-1}) + x_k) / (a + 1),   a = alpha T / dt.

    T = 0: no filter (y = x). DC gain 1; the first sample passes unchanged.
    """

    __slots__ = ("lag_s", "alpha", "_x", "_y", "_primed")

    def __init__(self, lag_s: float, alpha: float) -> None:
        self.lag_s = lag_s
        self.alpha = alpha
        self._x = self._y = 0.0
        self._primed = False

    def reset(self) -> None:
        self._primed = False

    def update(self, x: float, dt_s: float) -> float:
        if self.lag_s <= 0.0:
            return x
        if not self._primed or dt_s <= 0.0:
            self._x = self._y = x
            self._primed = True
            return x
        a = self.alpha * self.lag_s / dt_s
        y = (a * self._y + (self.lag_s / dt_s) * (x - self._x) + x) / (a + 1.0)
        self._x, self._y = x, y
        return y
