"""``usv-sim robustness``: the envelope of the practical law (and the printed yaw law beside it)
under each impairment alone and the two combined cases, over seeded random initial poses.

Every run is a ``runner.Job`` on the practical preset at 50 Hz: the cell's overrides, a random
pose (plan._random_pose), and per-pose impairment seeds. Success: not diverged, and every
follower's true distance error settles below max(0.5 m, 3 sigma) and stays there over the last
20 s (the scenario's [verdict] settle bound set to that). Writes ROBUSTNESS.md, robustness.json
and heat maps (robustness_report.py).
"""

from __future__ import annotations

import json
import os
import random
import sys
import time
from pathlib import Path

from .batch_jobs import run_jobs
from .cluster import cluster_threads, connect
from .plan import QUICK_DURATION_S, SCENARIOS, _random_pose
from .robustness_cells import CELLS, CELLS_BY_NAME, LAWS
from .runner import Job, clean_json

POSES = 50
QUICK_POSES = 2
SEED = 20261217


def plan(cells: list[str], poses: int, quick: bool) -> list[Job]:
    dur = (f"duration_s={QUICK_DURATION_S:g}",) if quick else ()
    jobs = []
    for scn in SCENARIOS:
        rng = random.Random(SEED + SCENARIOS.index(scn))
        pose_sets = [_random_pose(scn, rng) for _ in range(poses)]
        for name in cells:
            cell = CELLS_BY_NAME[name]
            tol = max(0.5, 3.0 * cell.sigma_m)
            for p, pose in enumerate(pose_sets):
                seeds = (f"impairments.own_state.seed={1000 + p}", f"impairments.leader_link.seed={2000 + p}")
                for law, (_, law_sets) in LAWS.items():
                    jobs.append(Job(scn, "practical", cell.sets + law_sets + pose + seeds + dur
                                    + (f"verdict.settle_dist_m={tol:g}",), None, False,
                                    {"section": "robustness", "scn": scn, "cell": name, "ctrl": law, "value": p}))
    return jobs


def robustness(out_dir: str, jobs: int | None = None, quick: bool = False, cells: list[str] | None = None,
               poses: int | None = None, engine: str = "batch", scheduler: str | None = None) -> int:
    """The envelope -> ROBUSTNESS.md; the runs of a cell that share a scenario run as one batch
    (batch_jobs.py) unless the cell needs a feature the batch engine has not vectorized; on local
    processes, or on the dask cluster whose scheduler is at ``scheduler`` (tcp://HOST:8786)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = cells or [c.name for c in CELLS]
    unknown = [c for c in names if c not in CELLS_BY_NAME]
    if unknown:
        raise ValueError(f"unknown cell(s) {', '.join(unknown)}; cells: {', '.join(CELLS_BY_NAME)}")
    runs = plan(names, poses or (QUICK_POSES if quick else POSES), quick)
    client = connect(scheduler) if scheduler else None
    try:
        workers = jobs or (cluster_threads(client) if client is not None else os.cpu_count() or 1)
        sys.stderr.write(f"robustness: {len(runs)} runs on {workers} worker(s) -> {out}\n")
        t0 = time.time()
        results = run_jobs(runs, workers, "robustness", engine=engine, client=client)
    finally:
        if client is not None:
            client.close()
    (out / "robustness.json").write_text(json.dumps(clean_json(results), indent=1) + "\n")
    from .robustness_report import write_robustness

    path = write_robustness(out, results, quick=quick, elapsed_s=time.time() - t0, workers=workers)
    print(f"wrote {path}")
    return 0
