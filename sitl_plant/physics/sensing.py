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


def _ieee_remainder(x: np.ndarray, y: float) -> np.ndarray:
    """math.remainder(x, y) over arrays, CPython's algorithm (m_remainder), bit for bit."""
    absx = np.abs(x)
    m = np.fmod(absx, y)
    c = y - m
    tie = m - 2.0 * np.fmod(0.5 * (absx - m), y)
    return np.copysign(1.0, x) * np.where(m < c, m, np.where(m > c, -c, tie))


class BatchOwnStateSensor:
    """OwnStateSensor for L lanes at once (the batch engine): lane j = follower i of a run with
    seed s draws from ``default_rng([s, i])`` as the one-run sensor does, ``block`` measurements
    at a time (one stream: drawing 8 x block at once gives the same numbers as 6 + 2 per
    measurement). Same delay, noise and bias arithmetic, per lane; the same bits."""

    def __init__(self, cfg: OwnStateNoise, seeds: list[int], follower_index: list[int], step_s: float,
                 block: int = 256) -> None:
        self.cfg, self.step_s, self.block = cfg, step_s, block
        self.delay_steps = int(math.floor(cfg.latency_s / step_s + 1e-9)) if cfg.enabled else 0
        self._hist: deque = deque(maxlen=self.delay_steps + 1)
        self._rngs = [np.random.default_rng([s, i]) for s, i in zip(seeds, follower_index)]
        self._bias = np.zeros((len(seeds), 2))
        self._draws, self._next = None, block
        self._last_t: float | None = None

    def record(self, x: np.ndarray) -> None:
        self._hist.append(np.array(x, dtype=float))

    def _white(self) -> np.ndarray:
        if self._next == self.block:
            self._draws = np.stack([rng.standard_normal((self.block, 8)) for rng in self._rngs], axis=1)
            self._next = 0
        self._next += 1
        return self._draws[self._next - 1]

    def measure(self, t_s: float) -> np.ndarray:
        c = self.cfg
        if not c.enabled:
            return self._hist[-1].copy()
        if self._last_t is not None and t_s == self._last_t:
            return self._last.copy()
        x = np.array(self._hist[0], dtype=float, order="F")
        dt = 0.0 if self._last_t is None else max(t_s - self._last_t, 0.0)
        self._last_t = t_s
        d = self._white()
        self._bias = self._bias + c.position_walk_m_sqrt_s * math.sqrt(dt) * d[:, 6:8]
        x[:, 0] += c.position_sigma_m * d[:, 0] + self._bias[:, 0]
        x[:, 1] += c.position_sigma_m * d[:, 1] + self._bias[:, 1]
        x[:, 2] = _ieee_remainder(x[:, 2] + c.heading_sigma_rad * d[:, 2], 2 * math.pi)
        x[:, 3] += c.velocity_sigma_ms * d[:, 3]
        x[:, 4] += c.velocity_sigma_ms * d[:, 4]
        x[:, 5] += c.yaw_rate_sigma_rads * d[:, 5]
        self._last = x
        return x.copy()
