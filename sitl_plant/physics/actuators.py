"""Thrusters between the command and the hull: ``Thrusters``.

Per physics step h, from the held command c to the applied thrust a (each of τu, τr):
    first-order lag   a' = c + (a - c) exp(-h / T)     (T = lag_*_s; exact for c held over h)
    slew-rate limit   |a' - a| <= S h                  (S = slew_*; 0 = none)
The applied value is what the hull integrates over the step (held inside RK4). Disabled: a = c.
"""

from __future__ import annotations

import math

import numpy as np

from sitl_plant.impairments import ThrusterModel


class Thrusters:
    def __init__(self, cfg: ThrusterModel, n_vessels: int, step_s: float) -> None:
        self.cfg = cfg
        self.applied = np.zeros((n_vessels, 2))
        on = cfg.enabled
        lags = (cfg.lag_u_s, cfg.lag_r_s)
        self._keep = np.array([math.exp(-step_s / T) if on and T > 0 else 0.0 for T in lags])
        self._max_step = np.array([S * step_s if on and S > 0 else math.inf for S in (cfg.slew_u_n_s, cfg.slew_r_nm_s)])

    def step(self, command: np.ndarray) -> np.ndarray:
        """The thrust (N, 2) applied over the next physics step, given the held command (N, 2)."""
        if not self.cfg.enabled:
            self.applied = np.array(command, dtype=float)
            return self.applied
        target = command + (self.applied - command) * self._keep
        delta = np.clip(target - self.applied, -self._max_step, self._max_step)
        self.applied = self.applied + delta
        return self.applied
