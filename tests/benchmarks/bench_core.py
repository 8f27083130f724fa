"""Benchmark of the pure core: controller update and plant step cost.

Not a test: measured by the runner (``.venv/bin/python tests/benchmarks/run.py --only controller,plant``),
which prints each figure beside its baseline measured in the same run.

- controller: us per FormationController.update for the paper preset (printed law) and the
  practical preset, from a realistic mid-run state; ratio against the budget of one 50 Hz tick.
- plant: us per vessel per RK4 step (hull_rhs x4 + paper disturbance) for N vessels, vectorized,
  against a baseline that steps each vessel alone in a Python loop (N = 1, 10, 100, 1000, 10000).
"""

from __future__ import annotations

import time

import numpy as np

from autopilot.control import FormationController, Geometry, VesselState
from sitl_plant.physics.environment.paper import PaperDisturbance
from sitl_plant.physics.hull import HULL_PRESETS, hull_rhs, rk4_step
from sitl_plant.scenario import resolve


def _noop_update(dt, own, leader, geom):
    return None


def bench_controller(preset: str | None, n: int) -> list[float]:
    """us per FormationController.update (preset None: the no-op baseline), the first 10 % dropped."""
    scn = resolve("paper-line", preset or "paper")
    update = FormationController(scn.controller).update if preset else _noop_update
    geom = Geometry(5.0, 1.5708)
    rng = np.random.default_rng(1)
    samples = []
    dt = scn.control_period_s
    for k in range(n):
        own = VesselState(-4.0 + rng.normal(0, 0.5), 2.0 * k * dt + rng.normal(0, 0.5), 1.57 + rng.normal(0, 0.05),
                          2.0 + rng.normal(0, 0.1), rng.normal(0, 0.1), rng.normal(0, 0.02))
        leader = VesselState(0.0, 2.0 * k * dt, 1.5708, 2.0, 0.0, 0.0)
        t0 = time.perf_counter_ns()
        update(dt, own, leader, geom)
        samples.append((time.perf_counter_ns() - t0) / 1e3)
    return samples[n // 10:]


def bench_plant(n_vessels: int, steps: int, looped: bool) -> float:
    p = HULL_PRESETS["paper"]
    w_fn = PaperDisturbance()
    rng = np.random.default_rng(2)
    x = np.zeros((n_vessels, 6))
    x[:, 3] = rng.uniform(0, 3, n_vessels)
    tau = np.column_stack([np.full(n_vessels, 5e4), np.full(n_vessels, 1e6)])
    h = 0.01
    if looped:
        xs = [x[i:i + 1].copy() for i in range(n_vessels)]
        taus = [tau[i:i + 1] for i in range(n_vessels)]
        t0 = time.perf_counter()
        for k in range(steps):
            for i in range(n_vessels):
                ti = taus[i]
                xs[i] = rk4_step(lambda t, s: hull_rhs(s, ti, w_fn(t, s), p), k * h, xs[i], h)
        el = time.perf_counter() - t0
    else:
        f = lambda t, s: hull_rhs(s, tau, w_fn(t, s), p)  # noqa: E731
        t0 = time.perf_counter()
        for k in range(steps):
            x = rk4_step(f, k * h, x, h)
        el = time.perf_counter() - t0
    return el / steps / n_vessels * 1e6
