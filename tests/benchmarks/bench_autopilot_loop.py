"""Benchmark of the autopilot's real-time loop: lateness and compute time at 50 and 100 Hz.

Not a test: measured by the runner (``.venv/bin/python tests/benchmarks/run.py --only realtime``).
Starts a real plant (real time), a virtual leader and two follower autopilots for ``seconds`` of
wall time, then reads the followers' MCAP logs: the start lateness (actual start - absolute
deadline) and the compute time of every tick, and the overrun count. Baseline in the same run: the
lateness of a bare ``time.sleep`` loop at the same rate in this process (the OS's floor).
"""

from __future__ import annotations

import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: shared helpers
from plantproc import start_plant, stop  # noqa: E402
from swarmproc import line_formation, start_autopilot  # noqa: E402


def sleep_lateness(rate_hz: float, seconds: float) -> list[float]:
    """ms of lateness of a bare absolute-deadline sleep loop (the baseline)."""
    period, t0, out = 1.0 / rate_hz, time.monotonic(), []
    k = 1
    while time.monotonic() - t0 < seconds:
        deadline = t0 + k * period
        time.sleep(max(deadline - time.monotonic(), 0.0))
        out.append((time.monotonic() - deadline) * 1e3)
        k += 1
    return out[10:]


def run(rate_hz: float, seconds: float) -> dict:
    """{"lateness_ms", "compute_ms", "sleep_lateness_ms": samples of both followers, "overruns": sum}."""
    from mcap.reader import make_reader

    from autopilot.msgs import ControllerStatus

    out = {"lateness_ms": [], "compute_ms": [], "overruns": 0}
    with tempfile.TemporaryDirectory() as d:
        zport, cfgs, logs = line_formation(Path(d), "realtime", rate_hz)
        plant = start_plant(zport, "--scenario", "paper-line")
        aps = [start_autopilot(cfgs[v]) for v in (1, 2, 3)]
        out["sleep_lateness_ms"] = sleep_lateness(rate_hz, seconds)  # meanwhile: the baseline
        for a in aps:
            stop(a, signal.SIGINT)
        stop(plant, signal.SIGINT)
        for vid in (2, 3):
            with open(logs / f"autopilot-{vid}.mcap", "rb") as f:
                r = make_reader(f)
                st = [ControllerStatus.FromString(m.data) for _, _, m in r.iter_messages(topics=[f"usv/{vid}/status"])]
                meta = {x.name: x.metadata for x in r.iter_metadata()}
            out["lateness_ms"] += [s.lateness_ns / 1e6 for s in st[10:]]
            out["compute_ms"] += [s.compute_ns / 1e6 for s in st[10:]]
            out["overruns"] += int(meta.get("counters", {}).get("overruns", 0))
    return out
