"""Benchmark of the plant: physics step cost per vessel vs N, and the state-publish rate.

Not a test: measured by the runner (``.venv/bin/python tests/benchmarks/run.py --only plant,publish``).

- step: PlantCore.step (RK4 of eq. (1) for all N hulls + the paper's loads), us per vessel;
- publish: VesselState build + serialize + zenoh put over loopback TCP to a subscriber in a
  second session, messages per second sustained, and the share received.
"""

from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: shared test helpers
from plantproc import free_port  # noqa: E402
from sitl_plant.process.core import PlantCore, PlantSettings
from sitl_plant.scenario import build, load_document


def make_core(n: int) -> PlantCore:
    doc = load_document("paper-line")
    presets = doc.pop("presets")
    doc = copy.deepcopy(doc)
    for k, v in presets["practical"].items():
        if isinstance(v, dict):
            doc[k].update(v)
    f0 = doc["followers"][0]
    doc["followers"] = [dict(f0, id=10 + i, x_m=float(i % 100) * 10.0, y_m=float(i // 100) * 10.0) for i in range(n)]
    scn = build(doc)
    core = PlantCore(scn, PlantSettings.from_scenario(scn))
    for i, vid in enumerate(core.ids):
        core.tau[i] = (5e4, 1e6)
    return core


def bench_step(n: int, repeats: int = 5) -> list[float]:
    """us per vessel per PlantCore.step, one sample per repeat."""
    core = make_core(n)
    steps = max(20, min(1000, 100000 // n))
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            core.step()
        samples.append((time.perf_counter() - t0) / steps / n * 1e6)
    return samples


def bench_publish(n: int, port: int, seconds: float = 2.0) -> tuple[float, float]:
    from autopilot.zenoh_link import open_session

    a = open_session([f"tcp/127.0.0.1:{port}"])
    b = open_session(["tcp/127.0.0.1:0"], [f"tcp/127.0.0.1:{port}"])
    got = [0]
    sub = b.declare_subscriber("usv/*/state", lambda s: got.__setitem__(0, got[0] + 1))
    core = make_core(n)
    pubs = {vid: a.declare_publisher(f"usv/{vid}/state") for vid in core.kinematic_ids + core.ids}
    time.sleep(0.5)
    sent = 0
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for m in core.state_messages():
            pubs[m.vessel_id].put(m.SerializeToString())
            sent += 1
    el = time.perf_counter() - t0
    time.sleep(0.5)
    sub.undeclare()
    b.close()
    a.close()
    return sent / el, got[0] / max(sent, 1)
