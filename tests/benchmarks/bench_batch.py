"""Batch studies: R runs of one scenario through the batch engine against the one-run path,
measured in the same process run (issue 14, item 6).

    .venv/bin/python tests/benchmarks/bench_batch.py [--runs 1000] [--workers 2] [--baseline 4]
        [--scenario paper-line] [--duration 80] [--cell gnss] [--json out.json]

Each run: the practical preset (50 Hz control, 100 Hz physics) from a seeded random pose
(plan._random_pose), metrics and verdict included (what ``usv-sim robustness`` does per run).
- baseline: ``runner.run_job`` one run at a time in this process (today's path, 1 core):
  seconds per run, median / p99 / max over ``--baseline`` runs;
- batch: ``batch_jobs.run_jobs`` on ``--workers`` processes, end to end (planning, resolving,
  simulating, metrics, pool): wall time; per run = wall x workers / runs (core-seconds per run,
  so the ratio does not credit the batch with the second core); per task (one chunk) too.
Prints a Markdown table and, with --json, writes the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from sitl_plant.study import batch_jobs  # noqa: E402
from sitl_plant.study.plan import _random_pose  # noqa: E402
from sitl_plant.study.runner import Job, run_job  # noqa: E402


def _jobs(scenario: str, runs: int, duration_s: float, cell: str | None = None) -> list[Job]:
    """Random poses; with a robustness cell, its impairments and per-run seeds (as robustness.plan)."""
    from sitl_plant.study.robustness_cells import CELLS_BY_NAME

    rng = random.Random(20261217)
    extra = CELLS_BY_NAME[cell].sets if cell else ()
    return [Job(scenario, "practical", extra + _random_pose(scenario, rng) + (
        f"duration_s={duration_s:g}", f"impairments.own_state.seed={1000 + k}", f"impairments.leader_link.seed={2000 + k}"),
        None, False, {"value": k}) for k in range(runs)]


def _stats(xs) -> dict:
    a = np.asarray(xs, float)
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max()), "n": len(a)}


def _timed_tasks(jobs, workers):
    """run_jobs' plan, each task timed in its worker: (wall s, per-task s per run, results)."""
    from concurrent.futures import ProcessPoolExecutor

    tasks, _ = batch_jobs.plan_tasks(jobs, workers)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers) as pool:
        out = list(pool.map(_timed_task, tasks))
    wall = time.perf_counter() - t0
    return wall, [dt / len(res) for dt, res in out], [m for _, res in out for m in res]


def _timed_task(task):
    t0 = time.perf_counter()
    res = batch_jobs.run_task(task)
    return time.perf_counter() - t0, res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline", type=int, default=4, help="one-run path runs timed (1 core)")
    ap.add_argument("--scenario", default="paper-line")
    ap.add_argument("--duration", type=float, default=80.0)
    ap.add_argument("--cell", default=None, help="a robustness cell's impairments (robustness_cells.py), e.g. gnss")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    jobs = _jobs(args.scenario, args.runs, args.duration, args.cell)
    one = []
    for job in jobs[: args.baseline]:
        t0 = time.perf_counter()
        ref = run_job(job)
        one.append(time.perf_counter() - t0)
    wall, per_task, results = _timed_tasks(jobs, args.workers)
    per_run_core_s = wall * args.workers / args.runs
    base = _stats(one)
    verdicts = {v: sum(m["verdict"] == v for m in results) for v in {m["verdict"] for m in results}}
    fig = {"scenario": args.scenario, "cell": args.cell, "runs": args.runs, "duration_s": args.duration, "workers": args.workers,
           "cpus": os.cpu_count(), "one_run_s": base, "batch_wall_s": wall, "batch_per_run_core_s": per_run_core_s,
           "batch_task_per_run_s": _stats(per_task), "speedup_per_run": base["median"] / per_run_core_s,
           "verdicts": verdicts, "baseline_verdict": ref["verdict"]}
    print(f"| figure ({args.runs} runs of {args.scenario}{', cell ' + args.cell if args.cell else ''}, practical, "
          f"{args.duration:g} s, {args.workers} workers) "
          "| median | p99 | max | baseline (one-run path, same run) |")
    print("|---|---|---|---|---|")
    print(f"| one-run path, s per run (1 core, {base['n']} runs) | {base['median']:.3f} | {base['p99']:.3f} | "
          f"{base['max']:.3f} | — |")
    ts = fig["batch_task_per_run_s"]
    print(f"| batch, s per run inside a chunk ({ts['n']} chunks) | {ts['median']:.4f} | {ts['p99']:.4f} | "
          f"{ts['max']:.4f} | {base['median']:.3f} |")
    print(f"| batch, wall for all runs (s; target <= 60) | {wall:.1f} | | | "
          f"{base['median'] * args.runs / args.workers:.0f} (extrapolated) |")
    print(f"| batch, core-s per run (wall x workers / runs) | {per_run_core_s:.4f} | | | {base['median']:.3f} |")
    print(f"| speed-up per run (target >= 30x) | {fig['speedup_per_run']:.0f}x | | | 1x |")
    print(f"\nverdicts: {verdicts}")
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
