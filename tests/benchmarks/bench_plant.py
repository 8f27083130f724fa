"""Benchmark of the plant: physics step cost per vessel vs N, and the state-publish rate.

Not a test: measured by the runner (``.venv/bin/python tests/benchmarks/run.py --only plant,publish,sea``).

- step: PlantCore.step (RK4 of eq. (1) for all N hulls + the paper's loads), us per vessel;
- messages: the messages a physics tick records (every vessel's state, applied command and
  loads: plant_messages.py), us per vessel, beside the step of the same vessels;
- publish: VesselState build + serialize + zenoh put over loopback TCP to a subscriber in a
  second session, messages per second sustained, and the share received;
- sea (``bench_sea_pace``, ``bench_process_publish``): N hulls with every load on (the sea-state
  scenario's waves, gusty wind and current) at their own rate against every-step evaluation: the
  pace of PlantCore.step, and the plant process publishing N states at 10 Hz in real time to a
  zenoh subscriber in another process that counts them.
"""

from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: shared test helpers
from plantproc import free_port  # noqa: E402
from sitl_plant.physics.environment.waves import _BLOCK_ROWS, IrregularWaves
from sitl_plant.physics.hull import hull_rhs, rk4_step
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


def _us_per_vessel(run, calls: int, vessels: int, repeats: int) -> list[float]:
    """us per vessel per call of ``run``, one sample per repeat of ``calls`` calls."""
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            run()
        samples.append((time.perf_counter() - t0) / calls / vessels * 1e6)
    return samples


def bench_step(n: int, repeats: int = 5) -> list[float]:
    """us per vessel per PlantCore.step, one sample per repeat."""
    core = make_core(n)
    return _us_per_vessel(core.step, max(20, min(1000, 100000 // n)), n, repeats)


def bench_messages(n: int, repeats: int = 5) -> list[float]:
    """us per vessel for the messages one physics tick records (state, applied command, loads)."""
    core = make_core(n)

    def tick() -> None:
        core.state_messages(publish=False)
        core.applied_messages()
        core.load_messages()
    return _us_per_vessel(tick, max(20, min(1000, 20000 // n)), n + 1, repeats)  # + the kinematic leader's state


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


# --- the plant at scale with every load on (README "Plant at scale") -------------------------------

def make_sea_scenario(n: int, load_rate_hz: float, state_rate_hz: float = 50.0):
    """sea-state (JONSWAP waves, gusty wind, current, the paper's disturbance) with n followers on a
    10 m grid; load_rate_hz for the waves and the wind (0: every RK4 stage, the path before
    physics/environment/sampling.py)."""
    doc = load_document("sea-state")
    doc.pop("presets", None)
    for sec in ("waves", "wind"):
        doc["environment"][sec]["load_rate_hz"] = float(load_rate_hz)
    doc["plant"]["state_rate_hz"] = float(state_rate_hz)
    f0 = doc["followers"][0]
    doc["followers"] = [dict(f0, id=10 + i, x_m=float(i % 100) * 10.0, y_m=float(i // 100) * 10.0) for i in range(n)]
    return build(doc)


def bench_sea_pace(n: int, load_rate_hz: float, sim_s: float, repeats: int = 3) -> tuple[list[float], list[float]]:
    """Sim s per wall s, and per CPU s of this process, of PlantCore.step (100 Hz physics, every
    load on), one sample per repeat (the CPU figure is what an idle core would do on a shared box)."""
    scn = make_sea_scenario(n, load_rate_hz)
    core = PlantCore(scn, PlantSettings.from_scenario(scn))
    core.tau[:] = (5e4, 1e6)
    steps = max(1, int(round(sim_s / core.h_s)))
    for _ in range(min(steps, 10)):  # warm-up
        core.step()
    wall, cpu = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(steps):
            core.step()
        wall.append(steps * core.h_s / (time.perf_counter() - t0))
        cpu.append(steps * core.h_s / max(time.process_time() - c0, 1e-9))
    return wall, cpu


def sea_floor_pace(n: int, load_rate_hz: float, repeats: int = 3) -> list[float]:
    """A floor, in sim s per wall s, for bench_sea_pace's fleet with numpy and this wave model (its
    components, its 10 Hz knots): per physics step the bare RK4 of eq. (1) with no loads
    (hull_rhs four times), plus per load knot (1 / load_rate_hz) only the float32 sin and cos of
    the wave phase of every (vessel, component) pair, in the kernel's blocks
    (physics/environment/waves.py), and nothing else of the loads. One sample per repeat."""
    scn = make_sea_scenario(n, load_rate_hz)
    core = PlantCore(scn, PlantSettings.from_scenario(scn))
    waves = next(m.model for m in core.loads.models if isinstance(getattr(m, "model", None), IrregularWaves))
    phases = np.random.default_rng(0).uniform(-np.pi, np.pi, (n, waves.amp_m.size)).astype(np.float32)

    def sincos():
        for i in range(0, n, _BLOCK_ROWS):
            np.sin(phases[i:i + _BLOCK_ROWS]), np.cos(phases[i:i + _BLOCK_ROWS])

    x, tau, w, hull, h = core.x, core.tau, np.zeros((n, 3)), scn.hull, core.h_s
    steps_per_knot = 1.0 / (load_rate_hz * h)
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(20):
            rk4_step(lambda tt, xs: hull_rhs(xs, tau, w, hull), 0.0, x, h)
        t1 = time.perf_counter()
        for _ in range(3):
            sincos()
        t2 = time.perf_counter()
        out.append(h / ((t1 - t0) / 20 + (t2 - t1) / 3 / steps_per_knot))
    return out


_COUNTER = """
import os, sys, time
from autopilot.zenoh_link import open_session
s = open_session(["tcp/127.0.0.1:0"], [sys.argv[1]])
got = [0]
sub = s.declare_subscriber("usv/*/state", lambda sample: got.__setitem__(0, got[0] + 1))
print("ready", flush=True)
sys.stdin.readline()  # the plant has stopped: count what is still in flight, until 1 s passes without a sample
last, end = -1, time.monotonic() + 30.0
while got[0] != last and time.monotonic() < end:
    last = got[0]
    time.sleep(1.0)
print(got[0], flush=True)
os._exit(0)  # no orderly zenoh shutdown needed
"""


def bench_process_publish(n: int, load_rate_hz: float, seconds: float, state_rate_hz: float = 10.0) -> dict:
    """The plant process (cli.PlantProcess: real time, 100 Hz physics, n vessels' state at
    state_rate_hz, every load on) for ``seconds`` of sim time, and a zenoh subscriber in another
    process counting every usv/*/state sample (until none has come for 1 s: a subscriber that is
    behind still receives its backlog; counting too early showed 50-80 % "lost" that all came).
    Returns sent, received, the share received, both per wall second of the plant's run, and the
    pace (sim s per wall s)."""
    import subprocess

    from sitl_plant.process.cli import PlantProcess, build_parser

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    scn = make_sea_scenario(n, load_rate_hz, state_rate_hz)
    # usv-plant's own parser: every option the process reads has its default (a hand-made
    # Namespace lost --zenoh-mode when it was added, and the benchmark failed)
    args = build_parser().parse_args(["--scenario", "sea-state", "--zenoh", endpoint, "--duration", str(seconds)])
    plant = PlantProcess(args, scn)
    counter = subprocess.Popen([sys.executable, "-c", _COUNTER, endpoint], stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)
    try:
        assert counter.stdout.readline().strip() == "ready"
        time.sleep(1.0)  # the subscription reaches the plant's session
        sent = [0]
        pubs = plant.outbox.pubs
        for vid, pub in list(pubs.items()):  # count the plant's own puts, unchanged otherwise
            pubs[vid] = _Counting(pub, sent)
        t0 = time.perf_counter()
        plant.run()
        wall = time.perf_counter() - t0
        counter.stdin.write("stop\n")
        counter.stdin.flush()
        got = int(counter.stdout.readline().strip())
        counter.wait(timeout=30)
    finally:
        if counter.poll() is None:
            counter.kill()
        plant.close()
    return {"sent": sent[0], "received": got, "share": got / max(sent[0], 1), "states_per_s": sent[0] / wall,
            "received_per_s": got / wall, "pace": plant.core.t_s / wall, "overruns": plant.overruns}


class _Counting:
    def __init__(self, pub, counter: list) -> None:
        self.pub, self.counter = pub, counter

    def put(self, payload) -> None:
        self.counter[0] += 1
        self.pub.put(payload)
