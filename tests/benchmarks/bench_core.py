"""Benchmark of the pure core: controller update and plant step cost.

Not a test: prints figures (median, p99, ratios against baselines measured in the same run).

    .venv/bin/python tests/benchmarks/bench_core.py [--repeat N]

- controller: us per FormationController.update for the paper preset (printed law) and the
  practical preset, from a realistic mid-run state; ratio against the budget of one 50 Hz tick.
- plant: us per vessel per RK4 step (hull_rhs x4 + paper disturbance) for N vessels, vectorized,
  against a baseline that steps each vessel alone in a Python loop (N = 1, 10, 100, 1000, 10000).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from autopilot.control import FormationController, Geometry, VesselState
from sitl_plant.physics.environment.paper import PaperDisturbance
from sitl_plant.physics.hull import HULL_PRESETS, hull_rhs, rk4_step
from sitl_plant.scenario import resolve


def _stats(samples_s: list[float]) -> tuple[float, float]:
    us = sorted(s * 1e6 for s in samples_s)
    return statistics.median(us), us[min(len(us) - 1, int(0.99 * len(us)))]


def bench_controller(preset: str, n: int) -> tuple[float, float]:
    scn = resolve("paper-line", preset)
    c = FormationController(scn.controller)
    geom = Geometry(5.0, 1.5708)
    rng = np.random.default_rng(1)
    samples = []
    dt = scn.control_period_s
    for k in range(n):
        own = VesselState(-4.0 + rng.normal(0, 0.5), 2.0 * k * dt + rng.normal(0, 0.5), 1.57 + rng.normal(0, 0.05),
                          2.0 + rng.normal(0, 0.1), rng.normal(0, 0.1), rng.normal(0, 0.02))
        leader = VesselState(0.0, 2.0 * k * dt, 1.5708, 2.0, 0.0, 0.0)
        t0 = time.perf_counter()
        c.update(dt, own, leader, geom)
        samples.append(time.perf_counter() - t0)
    return _stats(samples[n // 10:])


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=20000, help="controller updates per preset")
    args = ap.parse_args()
    print("controller update (paper-line scenario inputs)")
    print(f"{'preset':12s} {'median us':>10s} {'p99 us':>10s} {'share of a 50 Hz tick':>22s}")
    for preset in ("paper", "practical"):
        med, p99 = bench_controller(preset, args.repeat)
        print(f"{preset:12s} {med:10.1f} {p99:10.1f} {med / 20000:21.4%}")
    print()
    print("plant RK4 step, us per vessel (paper hull + paper disturbance)")
    print(f"{'N':>6s} {'vectorized':>11s} {'per-vessel loop':>16s} {'speed-up':>9s}")
    for n in (1, 10, 100, 1000, 10000):
        steps = max(20, min(2000, 200000 // n))
        vec = min(bench_plant(n, steps, False) for _ in range(3))
        loop_n = min(n, 100)  # the looped baseline is linear in N: measure on <= 100 vessels
        loop = bench_plant(loop_n, max(20, 20000 // loop_n), True)
        print(f"{n:6d} {vec:11.3f} {loop:16.3f} {loop / vec:8.1f}x")


if __name__ == "__main__":
    main()
