"""The paper's sinusoidal disturbance (Sec. 5), re-exported from ``sitl_plant.disturbance``.

    W(t) = A * [sin(0.2 t), 1 + 2 sin(0.3 t), 2]   (N, N, N.m), A = ``amplitude`` (default 4 kN),

the same for every hull and independent of the state. The implementation stays in
``sitl_plant.disturbance`` (single source); this module only gives it a place next to the other
environmental models.
"""

from __future__ import annotations

from sitl_plant.disturbance import NoLoads, PaperDisturbance

__all__ = ["PaperDisturbance", "NoLoads"]
