"""A study's ``Job``s on a process pool, the ones that share a scenario batched together.

``run_jobs(jobs, workers)`` returns what ``[run_job(j) for j in jobs]`` returns (same metrics,
same verdicts, same order), faster: jobs that differ only in what may vary within a batch
(follower poses and slots, float controller rows, [verdict], [impairments.model]; batch_sim.py)
are grouped, cut into chunks of at most ``CHUNK_RUNS`` runs (split further only until every
worker has one: a batch's cost per tick is mostly fixed below ~500 lanes, so wider is cheaper per
run), and each chunk is one ``simulate_batch`` in a worker. Everything else takes the one-run path,
explicitly: a job that writes files (out_dir: time series and figures), a group of fewer than
``MIN_BATCH_RUNS``, and a group whose scenario needs a feature the batch engine has not
vectorized (batch_sim.fallback_reason: none today); the counts and the reasons go to stderr.
``engine="one-run"`` runs every job one at a time (the old path, kept for comparison).

The tasks run on local worker processes, or, given a ``dask.distributed`` client
(``usv-sim reproduce|robustness --scheduler tcp://HOST:8786``), on a Dask cluster's workers
(cluster.py): the same plan, the same tasks, the results put back in job order, so the metrics
are those of the local path.
"""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

from autopilot.control.params import PARAMS_BY_NAME

from sitl_plant.metrics import controller_label, run_metrics
from sitl_plant.scenario import resolve

from .batch_sim import PER_RUN_FOLLOWER_KEYS, fallback_reason, simulate_batch
from .progress import progress as _progress
from .runner import Job, run_job

# Below this many runs a batch is not reliably faster than one run at a time (measured on 2
# loaded cores: 4 practical runs 2x faster, but 2-8 paper-preset runs at 1000 Hz 0.3-1x)
MIN_BATCH_RUNS = 8
CHUNK_RUNS = 500  # runs per batch: ~550 MB of records for 80 s at 50 Hz, 2 followers; wider is cheaper per run
ENGINES = ("batch", "one-run")


@dataclass(frozen=True)
class Task:
    indices: tuple[int, ...]  # positions in the study's job list
    jobs: tuple[Job, ...]
    batched: bool


def _per_run(assignment: str) -> bool:
    """Whether a --set may differ between the runs of one batch."""
    parts = assignment.split("=", 1)[0].strip().split(".")
    if parts[0] == "followers":
        return parts[-1] in PER_RUN_FOLLOWER_KEYS
    if parts[0] == "verdict" or parts[:2] == ["impairments", "model"] or parts[0] == "impairments" and parts[-1] == "seed":
        return True
    spec = PARAMS_BY_NAME.get(parts[-1].upper()) if parts[0] == "controller" and len(parts) == 2 else None
    return spec is not None and spec.kind is float


def plan_tasks(jobs: list[Job], workers: int, chunk_runs: int = CHUNK_RUNS, engine: str = "batch",
               min_runs: int = MIN_BATCH_RUNS) -> tuple[list[Task], Counter]:
    """The pool's tasks, and why runs took the one-run path (reason -> runs)."""
    singles, why = [], Counter()
    groups: dict[tuple, list[int]] = {}
    for i, job in enumerate(jobs):
        if engine != "batch" or job.out_dir:
            singles.append(i)
            why["one-run engine" if engine != "batch" else "writes time series and figures"] += 1
            continue
        groups.setdefault((job.scenario, job.preset, tuple(s for s in job.sets if not _per_run(s))), []).append(i)
    chunks = []
    for idx in groups.values():
        first = jobs[idx[0]]
        reason = (f"a group of fewer than {min_runs}" if len(idx) < min_runs
                  else fallback_reason(resolve(first.scenario, first.preset, list(first.sets))))
        if reason:
            singles += idx
            why[reason] += len(idx)
            continue
        size = math.ceil(len(idx) / math.ceil(len(idx) / chunk_runs))
        chunks += [idx[c:c + size] for c in range(0, len(idx), size)]
    # split the widest chunk until every worker has one (a wide batch is cheaper per run: split no more)
    while chunks and len(chunks) < workers and max(map(len, chunks)) >= 4:
        big = chunks.pop(max(range(len(chunks)), key=lambda k: len(chunks[k])))
        chunks += [big[: len(big) // 2], big[len(big) // 2:]]
    chunks.sort(key=len, reverse=True)  # widest first: the pool's tail is then short
    tasks = [Task(tuple(c), tuple(jobs[k] for k in c), True) for c in chunks]
    tasks += [Task((i,), (jobs[i],), False) for i in sorted(singles)]
    return tasks, why


def run_task(task: Task) -> list[dict]:
    """A task's metrics, in its order (a worker's entry point)."""
    if not task.batched:
        return [run_job(j) for j in task.jobs]
    scns = [resolve(j.scenario, j.preset, list(j.sets)) for j in task.jobs]
    try:
        results = simulate_batch(scns)
    except ValueError:  # not one structure after all (batch_key): one run at a time
        return [run_job(j) for j in task.jobs]
    out = []
    for job, scn, res in zip(task.jobs, scns, results):
        metrics = run_metrics(res, scn, controller_label(scn.controller))
        metrics["preset"] = job.preset  # the keys and order of runner.run_job
        metrics["overrides"] = list(job.sets)
        metrics["tag"] = dict(job.tag)
        out.append(metrics)
    return out


def run_jobs(jobs: list[Job], workers: int, label: str, engine: str = "batch",
             min_runs: int = MIN_BATCH_RUNS, client=None) -> list[dict]:
    """Every job's metrics in job order, on ``workers`` processes (or the tasks planned for
    ``workers`` on a dask ``client``'s cluster), with a progress line."""
    tasks, why = plan_tasks(jobs, workers, engine=engine, min_runs=min_runs)
    batched = sum(len(t.jobs) for t in tasks if t.batched)
    sys.stderr.write(f"{label}: {batched} runs in {sum(t.batched for t in tasks)} batch(es), "
                     f"{len(jobs) - batched} on the one-run path"
                     + (f", on the dask cluster at {client.scheduler.address}" if client is not None else "")
                     + "".join(f"\n  one-run: {n} ({reason})" for reason, n in why.items()) + "\n")
    results: list = [None] * len(jobs)
    t0, done = time.time(), 0
    if client is not None:
        from .cluster import run_on_cluster

    for task, metrics in (run_on_cluster(client, tasks, run_task) if client is not None else _on_processes(workers, tasks)):
        for k, m in zip(task.indices, metrics):
            results[k] = m
        done += len(task.indices)
        _progress(done, len(jobs), t0, label)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    return results


def _on_processes(workers: int, tasks: list[Task]):
    """(task, its metrics) as each finishes on a local process pool."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(run_task, t): t for t in tasks}
        for fut in as_completed(futs):
            yield futs[fut], fut.result()
