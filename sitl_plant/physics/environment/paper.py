"""The paper's sinusoidal disturbance (Sec. 5), and the zero load.

    W(t) = A * [sin(0.2 t), 1 + 2 sin(0.3 t), 2]   (N, N, N.m), A = ``amplitude`` (default 4 kN),

the same for every hull and independent of the state. A load model is a callable
``loads(t_s, x) -> (N, 3)`` (body frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PaperDisturbance:
    """Sec. 5: W(t) = amplitude * [sin(0.2 t), 1 + 2 sin(0.3 t), 2]  (N, N, N.m); same for all hulls."""

    amplitude: float = 4e3
    scale: float = 1.0  # 0 switches it off

    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        a = self.amplitude * self.scale
        w = np.empty((x.shape[0], 3))
        w[:, 0] = a * np.sin(0.2 * t_s)
        w[:, 1] = a * (1.0 + 2.0 * np.sin(0.3 * t_s))
        w[:, 2] = 2.0 * a
        return w


@dataclass(frozen=True)
class NoLoads:
    def __call__(self, t_s: float, x: np.ndarray) -> np.ndarray:
        return np.zeros((x.shape[0], 3))
