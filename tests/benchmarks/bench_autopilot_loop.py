"""Benchmark of the autopilot's real-time loop: lateness and compute time at 50 and 100 Hz.

Not a test: starts a real plant (real time), a virtual leader and two follower autopilots for
``--seconds`` of wall time per rate, then reads the followers' MCAP logs and prints p50 / p99 /
max of the start lateness (actual start - absolute deadline) and of the compute time per tick,
with the overrun count.

    .venv/bin/python tests/benchmarks/bench_autopilot_loop.py [--seconds 20]
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: shared helpers
from plantproc import start_plant, stop  # noqa: E402
from swarmproc import line_formation, start_autopilot  # noqa: E402


def run(rate_hz: float, seconds: float) -> None:
    from mcap.reader import make_reader

    from autopilot.msgs import ControllerStatus

    with tempfile.TemporaryDirectory() as d:
        zport, cfgs, logs = line_formation(Path(d), "realtime", rate_hz)
        plant = start_plant(zport, "--scenario", "paper-line")
        aps = [start_autopilot(cfgs[v]) for v in (1, 2, 3)]
        time.sleep(seconds)
        for a in aps:
            stop(a, signal.SIGINT)
        stop(plant, signal.SIGINT)
        for vid in (2, 3):
            lat, comp = [], []
            overruns = None
            with open(logs / f"autopilot-{vid}.mcap", "rb") as f:
                r = make_reader(f)
                for _, ch, m in r.iter_messages(topics=[f"usv/{vid}/status"]):
                    s = ControllerStatus.FromString(m.data)
                    lat.append(s.lateness_ns / 1e6)
                    comp.append(s.compute_ns / 1e6)
                meta = {x.name: x.metadata for x in r.iter_metadata()}
                overruns = meta.get("counters", {}).get("overruns")
            lat, comp = np.array(lat[10:]), np.array(comp[10:])
            print(f"{rate_hz:5.0f} Hz  usv{vid}  ticks {len(lat):6d}  lateness ms p50 {np.median(lat):6.3f} "
                  f"p99 {np.percentile(lat, 99):6.3f} max {lat.max():6.3f}   compute ms p50 {np.median(comp):6.3f} "
                  f"p99 {np.percentile(comp, 99):6.3f} max {comp.max():6.3f}   overruns {overruns}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    a = ap.parse_args()
    for rate in (50.0, 100.0):
        run(rate, a.seconds)


if __name__ == "__main__":
    main()
