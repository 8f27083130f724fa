"""A load model evaluated at its own rate, linear in time between evaluations.

The wave and gust loads are band-limited far below the 100 Hz physics rate: the JONSWAP
components stop at 3 wp (0.5 Hz for Tp = 6 s; a hull at 2 m/s meets them at most ~0.8 Hz) and the
Harris gusts at 0.5 Hz. Evaluating them at every RK4 stage costs O(N x components) four times per
physics step; ``SampledLoads`` evaluates the wrapped model at knots t_j = j dt (dt = 1 / rate_hz)
and interpolates linearly in time:

    w(t) = w_j + (t - t_j) / dt (w_{j+1} - w_j),        t_j <= t <= t_{j+1}.

Causality. The knot w_{j+1} is needed before the hulls reach t_{j+1}, so it is the model at
t_{j+1} and at the pose dead-reckoned there (eq. (1) kinematics, velocities held) from the first
state handed in after t_j:

    x_n += tau (u cos psi - v sin psi),  y_e += tau (u sin psi + v cos psi),  psi += tau r.

With rk4_step that is the state of the second stage of the step that starts at t_j (the first
call later than t_j); every path that integrates with rk4_step (plant core, in-process
simulator, batch engine, predict_open_loop) hands in the same states at the same times, so they
get the same knots (bit-compatibility is a property of the call sequence, not of the caller).
Calls at t_j or t_{j+1} themselves (k1, k4, the control tick, the plant's published loads) only
interpolate. A call outside [t_j, t_{j+2}] (a restart, time going back) evaluates both knots of
its interval from its own state.

Error (tests/test_environment.py checks both against every-step evaluation). Interpolation: for
one sinusoid of (encounter) frequency w, the linear interpolant's error is
-f''(s) s (dt - s) / 2 inside an interval, so its mean square over the interval and the phases is
w^4 dt^4 / 240 against a signal power 1/2: relative rms (w dt)^2 / sqrt(120). Summed over the load
spectrum: rel_rms = sqrt(sum_c P_c (w_c dt)^4 / 120 / sum_c P_c), P_c the power of component c in
that load (``interpolation_rms``). Prediction: the pose error of dead reckoning over dt is
a dt^2 / 2 (a the hull's acceleration), a wave phase error k a dt^2 / 2: 1e-3 rad at the JONSWAP
peak for dt = 0.1 s, second order and far below the interpolation error.
"""

from __future__ import annotations

import numpy as np

# a knot time and a call time closer than this fraction of dt are the same time (float times k h)
_SAME_TIME = 1e-9


def dead_reckon(x: np.ndarray, tau_s: float) -> np.ndarray:
    """The pose tau_s later with the body velocities held (eq. (1) kinematics, first order)."""
    out = x.copy()
    psi, u, v = x[:, 2], x[:, 3], x[:, 4]
    c, s = np.cos(psi), np.sin(psi)
    out[:, 0] += tau_s * (u * c - v * s)
    out[:, 1] += tau_s * (u * s + v * c)
    out[:, 2] += tau_s * x[:, 5]
    return out


def interpolation_rms(power: np.ndarray, omega_rads: np.ndarray, dt_s: float) -> float:
    """Predicted relative rms error of linear interpolation at step dt_s of a sum of sinusoids
    of powers ``power`` at (encounter) frequencies ``omega_rads`` (module docstring)."""
    p = np.asarray(power, float)
    return float(np.sqrt(np.sum(p * (np.asarray(omega_rads, float) * dt_s) ** 4) / 120.0 / np.sum(p)))


class SampledLoads:
    """``model`` (a load model ``loads(t_s, x) -> (N, 3)``) at knots every 1 / rate_hz,
    linear in time between them (module docstring). Stateful: one per integration."""

    def __init__(self, model, rate_hz: float) -> None:
        if not rate_hz > 0.0:
            raise ValueError(f"load_rate_hz: must be > 0 to sample, got {rate_hz!r}")
        self.model = model
        self.rate_hz = float(rate_hz)
        self.dt_s = 1.0 / self.rate_hz
        self.evaluations = 0  # calls of the wrapped model (the cost)
        self._j: int | None = None  # knots j and j + 1 are ready
        self._w0 = self._w1 = None

    def _eval(self, j: int, t_s: float, x: np.ndarray) -> np.ndarray:
        self.evaluations += 1
        t_knot = j * self.dt_s
        return self.model(t_knot, dead_reckon(x, t_knot - t_s) if t_knot != t_s else x)

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        dt, eps = self.dt_s, _SAME_TIME
        j = self._j
        pos = t_s / dt
        if j is None or self._w0.shape[0] != x.shape[0] or not (j - eps <= pos <= j + 2 + eps):
            j = int(np.floor(pos + eps))  # a restart: both knots of t's interval from this state
            self._j, self._w0, self._w1 = j, self._eval(j, t_s, x), self._eval(j + 1, t_s, x)
        elif pos > j + 1 + eps:  # the first call past knot j + 1: predict knot j + 2
            self._j, self._w0, self._w1 = j + 1, self._w1, self._eval(j + 2, t_s, x)
        lam = pos - self._j
        return self._w0 + lam * (self._w1 - self._w0)
