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
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .plan import make_plan
from .progress import progress as _progress
from .report import write_report
from .runner import clean_json, run_job


def reproduce(out_dir: str, jobs: int | None = None, quick: bool = False, robustness: bool = False) -> int:
    """The plan of plan.py -> REPORT.md; with ``robustness`` also the envelope of robustness.py
    (into DIR/robustness/), which REPORT.md then carries as its section 7."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = make_plan(out, quick)
    workers = jobs or os.cpu_count() or 1
    t0 = time.time()
    results: list = [None] * len(plan)  # in plan order, whatever order the runs finish in
    sys.stderr.write(f"reproduce: {len(plan)} runs on {workers} worker(s) -> {out}\n")
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(run_job, j): k for k, j in enumerate(plan)}
        for i, fut in enumerate(as_completed(futs), 1):
            results[futs[fut]] = fut.result()
            _progress(i, len(plan), t0)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    (out / "all_metrics.json").write_text(json.dumps(clean_json(results), indent=1) + "\n")
    if robustness:
        from .robustness import robustness as run_robustness

        run_robustness(str(out / "robustness"), jobs=jobs, quick=quick)
    path = write_report(out, results, quick=quick, elapsed_s=time.time() - t0, workers=workers)
    print(f"wrote {path}")
    return 0
