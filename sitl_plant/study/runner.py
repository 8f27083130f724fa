"""One simulation job end to end: resolve the scenario, simulate, write metrics/series/figures.

Shared by ``usv-sim run`` and the batch jobs of ``usv-sim reproduce`` (a job is a plain,
picklable description so it can run in a worker process).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from sitl_plant.metrics import controller_label, run_metrics
from sitl_plant.scenario import resolve
from .simulator import simulate


@dataclass(frozen=True)
class Job:
    scenario: str
    preset: str | None = None
    sets: tuple[str, ...] = ()
    out_dir: str | None = None  # write metrics.json, timeseries.npz, figures here
    figures: bool = True
    tag: dict = field(default_factory=dict)  # free-form labels for the report


def default_preset(scenario: str) -> str | None:
    from sitl_plant.scenario import load_document

    presets = load_document(scenario).get("presets", {})
    return "paper" if "paper" in presets else None


def run_job(job: Job, progress=None) -> dict:
    scn = resolve(job.scenario, job.preset, list(job.sets))
    res = simulate(scn, progress=progress)
    label = controller_label(scn.controller)
    metrics = run_metrics(res, scn, label)
    metrics["preset"] = job.preset
    metrics["overrides"] = list(job.sets)
    if job.out_dir:
        out = Path(job.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "metrics.json").write_text(json.dumps(clean_json(metrics), indent=2) + "\n")
        (out / "scenario.json").write_text(json.dumps(clean_json(scn.raw), indent=2) + "\n")
        res.save_npz(out / "timeseries.npz")
        if job.figures and len(res.t_s) > 1:
            from .figures import write_figures

            write_figures(res, scn, out, title=f"{label} @ {scn.control_rate_hz:g} Hz")
    metrics["tag"] = dict(job.tag)
    return metrics


def clean_json(o):
    """Strict JSON: non-finite floats become the strings "inf", "-inf", "nan"."""
    if isinstance(o, dict):
        return {str(k): clean_json(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [clean_json(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return str(o)
    return o
