"""What a follower's autopilot is told about its own hull: ``OwnStateSensor``.

A measurement taken at time t reports the true state at t - latency_s (the nearest physics step
before it, from a history the caller feeds every step), plus, per vessel and from one seeded
stream each:
- position: white noise N(0, σ²) per axis plus a random-walk bias b_{k+1} = b_k + N(0, q² Δt)
  (q = position_walk_m_sqrt_s; the bias' std grows as q √t, a GNSS solution's slow wander);
- heading N(0, σψ²) (wrapped), yaw rate N(0, σr²), body velocities u, v N(0, σv²) each.
Draws happen once per measurement in a fixed order, so the same seed and the same measurement
times give the same numbers in the simulator and in the plant process.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from sitl_plant.impairments import OwnStateNoise


class OwnStateSensor:
    def __init__(self, cfg: OwnStateNoise, n_vessels: int, step_s: float) -> None:
        self.cfg = cfg
        self.step_s = step_s
        self.delay_steps = int(math.floor(cfg.latency_s / step_s + 1e-9)) if cfg.enabled else 0
        self._hist: deque = deque(maxlen=self.delay_steps + 1)
        self._rngs = [np.random.default_rng([cfg.seed, i]) for i in range(n_vessels)]
        self._bias = np.zeros((n_vessels, 2))
        self._last_t: float | None = None

    def record(self, x: np.ndarray) -> None:
        """The true states (N, 6) after each physics step (and at t = 0)."""
        self._hist.append(np.array(x, dtype=float))

    def measure(self, t_s: float) -> np.ndarray:
        """(N, 6) what the autopilots are told at t_s: the delayed state plus noise."""
        c = self.cfg
        if not c.enabled:
            return self._hist[-1].copy()
        if self._last_t is not None and t_s == self._last_t:
            return self._last.copy()  # asked twice for the same instant: the same numbers
        x = self._hist[0].copy()  # delay_steps back (the oldest there is, before the history fills)
        dt = 0.0 if self._last_t is None else max(t_s - self._last_t, 0.0)
        self._last_t = t_s
        for i, rng in enumerate(self._rngs):
            white = rng.standard_normal(6)
            walk = rng.standard_normal(2)
            self._bias[i] += c.position_walk_m_sqrt_s * math.sqrt(dt) * walk
            x[i, 0] += c.position_sigma_m * white[0] + self._bias[i, 0]
            x[i, 1] += c.position_sigma_m * white[1] + self._bias[i, 1]
            x[i, 2] = math.remainder(x[i, 2] + c.heading_sigma_rad * white[2], 2 * math.pi)
            x[i, 3] += c.velocity_sigma_ms * white[3]
            x[i, 4] += c.velocity_sigma_ms * white[4]
            x[i, 5] += c.yaw_rate_sigma_rads * white[5]
        self._last = x
        return x.copy()
