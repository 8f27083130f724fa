"""A study's tasks (batch_jobs.plan_tasks) on a Dask cluster: ``usv-sim reproduce|robustness
--scheduler tcp://HOST:8786``.

``connect`` is the only place dask is imported (a run without --scheduler never loads it); the
tasks go to the cluster as they would to the local pool, and ``batch_jobs.run_jobs`` puts their
metrics back in job order, so a study's results are the local path's. A job that writes files
(reproduce's time series and figures) writes them in a temporary folder on its worker, and they
come back with its metrics and are written under its out_dir here: a worker on another host has
no DIR. Every worker host needs this project installed (the dist extra; sim for figures).
Light to import: the argparse type ``scheduler_address`` is used by usv-sim's parser.
"""

from __future__ import annotations

import re
import tempfile
import time
from dataclasses import replace
from pathlib import Path
SCHEDULER_FORM = re.compile(r"^(tcp|tls)://(\[[0-9a-fA-F:.]+\]|[^\s/:\[\]]+):([0-9]{1,5})$")
CONNECT_TIMEOUT_S = 10


def run_task_shipping_files(run_task, task) -> tuple[list[dict], list[tuple[str, str, bytes]]]:
    """``run_task(task)`` (batch_jobs') on a cluster worker: what its jobs write goes to a temporary
    folder there and comes back as (out_dir, relative path, bytes), to be written where the job asked."""
    if not any(j.out_dir for j in task.jobs):
        return run_task(task), []
    files = []
    with tempfile.TemporaryDirectory(prefix="usv-sim-job-") as tmp:
        jobs = tuple(replace(j, out_dir=f"{tmp}/{k}") if j.out_dir else j for k, j in enumerate(task.jobs))
        metrics = run_task(replace(task, jobs=jobs))
        for orig, moved in zip(task.jobs, jobs):
            if orig.out_dir:
                files += [(orig.out_dir, f.relative_to(moved.out_dir).as_posix(), f.read_bytes())
                          for f in sorted(Path(moved.out_dir).rglob("*")) if f.is_file()]
    return metrics, files


def scheduler_address(text: str) -> str:
    """An argparse ``type=`` for --scheduler: tcp://HOST:PORT or tls://HOST:PORT (port 1..65535)."""
    import argparse

    m = SCHEDULER_FORM.match(text)
    if not m or not 1 <= int(m.group(3)) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not like tcp://HOST:8786 (a dask scheduler's address)")
    return text


def connect(address: str):
    """A dask.distributed Client of the scheduler at address; none answering within
    CONNECT_TIMEOUT_S is a UserMistake (one line, exit 2), a missing dask the dist extra's line."""
    import socket

    from autopilot.console_script import UserMistake

    from distributed import Client  # ModuleNotFoundError: console_script names the dist extra

    m = SCHEDULER_FORM.match(address)
    try:  # a refused port or an unknown host is said at once (the Client would retry until its timeout)
        socket.create_connection((m.group(2).strip("[]"), int(m.group(3))), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise UserMistake(f"--scheduler {address}: cannot connect ({exc.strerror or exc})") from None
    try:
        return Client(address, timeout=f"{CONNECT_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserMistake(f"--scheduler {address}: no dask scheduler answered within {CONNECT_TIMEOUT_S} s "
                          f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None


def cluster_threads(client) -> int:
    """The cluster's worker threads (the number of tasks it runs at once), at least 1."""
    return max(1, sum(client.nthreads().values()))


def run_on_cluster(client, tasks: list, run_task):
    """(task, its metrics) as each batch_jobs.Task finishes on the dask cluster as ``run_task(task)``
    (passed in, pickled by reference: this module imports no study code); files written where asked."""
    from distributed import as_completed as dask_completed

    # pure=False: two equal tasks are still two runs (a key each, named for the dashboard)
    futs = {client.submit(run_task_shipping_files, run_task, t, pure=False, key=f"usv-sim-task-{i}-{time.time_ns()}"): t
            for i, t in enumerate(tasks)}
    try:
        for fut in dask_completed(list(futs), loop=client.loop):  # this client, not a default one
            metrics, files = fut.result()
            for out_dir, rel, data in files:
                path = Path(out_dir) / rel
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            yield futs[fut], metrics
    finally:
        client.cancel(list(futs))
