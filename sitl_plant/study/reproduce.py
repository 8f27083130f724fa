"""``usv-sim reproduce``: run the experiment plan of ``plan.py`` on a process pool (all cores by
default) and write ``DIR/REPORT.md`` (+ figures and per-run metrics) with ``report.py``.

Every run is a ``runner.Job`` (scenario + preset + --set overrides), so any number in the report
can be regenerated alone with ``usv-sim run SCENARIO --preset P --set ...``; the overrides are
printed next to each result.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

from .batch_jobs import run_jobs
from .cluster import cluster_threads, connect
from .plan import make_plan
from .report import write_report
from .runner import clean_json


def reproduce(out_dir: str, jobs: int | None = None, quick: bool = False, robustness: bool = False,
              engine: str = "batch", scheduler: str | None = None) -> int:
    """The plan of plan.py -> REPORT.md; with ``robustness`` also the envelope of robustness.py
    (into DIR/robustness/), which REPORT.md then carries as its section 7. ``engine``: runs that
    share a scenario are batched (batch_jobs.py), or "one-run" for every run alone; ``scheduler``
    (tcp://HOST:8786): on that dask cluster's workers instead of local processes."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = make_plan(out, quick)
    client = connect(scheduler) if scheduler else None
    try:
        workers = jobs or (cluster_threads(client) if client is not None else os.cpu_count() or 1)
        t0 = time.time()
        sys.stderr.write(f"reproduce: {len(plan)} runs on {workers} worker(s) -> {out}\n")
        results = run_jobs(plan, workers, "reproduce", engine=engine, client=client)  # in plan order
    finally:
        if client is not None:
            client.close()
    (out / "all_metrics.json").write_text(json.dumps(clean_json(results), indent=1) + "\n")
    if robustness:
        from .robustness import robustness as run_robustness

        run_robustness(str(out / "robustness"), jobs=jobs, quick=quick, engine=engine, scheduler=scheduler)
    path = write_report(out, results, quick=quick, elapsed_s=time.time() - t0, workers=workers)
    print(f"wrote {path}")
    return 0
