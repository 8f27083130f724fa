"""Benchmark of the lockstep swarm of real processes: steady-state pace and start-up.

- ``swarm``: ``usv-swarm --lockstep`` on paper-line (plant + virtual leader + N followers, 50 Hz
  control, 100 Hz physics, every process recording its MCAP); the pace is sim seconds per wall
  second over the plant's ``plant/tick`` records after the first 10 % (steady state), the
  start-up is the wall time from launching usv-swarm to its "ready:" line;
- ``floor``: floor_pingpong.py with the same processes, payload sizes and hops per tick;
- ``ceiling``: the in-process simulator (usv-sim's closed loop) on the same formation.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: shared helpers
from conftest import cli  # noqa: E402
from plantproc import _wait_line, free_port  # noqa: E402

HERE = Path(__file__).resolve().parent


def payload_sizes() -> dict[str, int]:
    """Bytes of each payload of one tick, from real messages."""
    from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, ControllerStatus, SimClock, VesselState
    from bench_loop_tick import _leader_frames

    state = VesselState(schema_version=SCHEMA_VERSION, vessel_id=2, stamp_ns=12_340_000_000, seq=617, tick=1234,
                        x_n_m=-4.9, y_e_m=24.7, psi_rad=1.57, u_ms=2.0, v_ms=0.01, r_rads=0.001, lat_deg=59.43,
                        lon_deg=10.48)
    cmd = ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=2, stamp_ns=12_340_000_000, seq=617,
                          state_tick=1234, tau_u_n=5e4, tau_r_nm=1e5, mode=2, epoch=2**63 + 1)
    status = ControllerStatus(schema_version=SCHEMA_VERSION, vessel_id=2, stamp_ns=12_340_000_000, seq=617, tick=1234,
                              **{f: 0.123 for f in ("e_x_m", "e_y_m", "e_psi_rad", "dist_m", "angle_rad", "v_x", "v_y",
                                                    "v_psi", "gamma_u_ms", "gamma_v_ms", "gamma_r_rads", "s_surge",
                                                    "s_yaw", "r_ref_rads", "tau_u_unsat_n", "tau_r_unsat_nm")},
                              compute_ns=250_000, mode=6)
    clock = SimClock(schema_version=SCHEMA_VERSION, stamp_ns=12_340_000_000, tick=1234, physics_step_ns=10_000_000)
    return {"state": state.ByteSize(), "cmd": cmd.ByteSize(), "status": status.ByteSize(), "clock": clock.ByteSize(),
            "mavlink": len(_leader_frames(615, 0.02))}  # a tick with the streams


def floor(followers: int, state_ticks: int) -> float:
    """Sim seconds per wall second of the bare ping-pong (the swarm's floor)."""
    sizes = [f"--{k}-bytes={v}" for k, v in payload_sizes().items()]
    port, udp = free_port(), {i: free_port() for i in range(2, followers + 2)}
    script = [sys.executable, str(HERE / "floor_pingpong.py")]
    hub = subprocess.Popen([*script, "hub", "--port", str(port), "--vessels", str(followers + 1), "--ticks",
                            str(2 * state_ticks), *sizes], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(0.3)
    others = [subprocess.Popen([*script, "relay", "--port", str(port), "--udp", ",".join(map(str, udp.values())),
                                *sizes])]
    others += [subprocess.Popen([*script, "follower", "--port", str(port), "--id", str(i), "--udp-in", str(p), *sizes])
               for i, p in udp.items()]
    try:
        _wait_line(hub, "ready", 60)
        out, err = hub.communicate(timeout=600)
        return float(out.split("pace")[1].split()[0])
    finally:
        for p in [hub, *others]:
            if p.poll() is None:
                p.kill()
            p.wait()


def swarm(followers: int, duration_s: float, host_many: int = 1) -> tuple[float, float]:
    """(steady-state pace in sim s per wall s, start-up to "ready:" in wall s) of a lockstep swarm,
    its followers one process each or ``host_many`` to a process (autopilot/host_many.py)."""
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "run"
        argv = [cli("usv-swarm"), "--lockstep", "--duration", str(duration_s), "-n", str(followers), "--log-dir",
                str(log), "--gcs-port", str(free_port()), "--zenoh-port", str(free_port()), "--peer-base-port",
                str(20000 + (os.getpid() % 400) * 100), *(["--host-many", str(host_many)] if host_many > 1 else [])]
        t0 = time.monotonic()
        p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        _wait_line(p, "ready:", 120)
        startup = time.monotonic() - t0
        out, err = p.communicate(timeout=600)
        if p.returncode != 0:
            raise RuntimeError(f"usv-swarm exit {p.returncode}: {err[-2000:]}")
        return plant_pace(log / "plant.mcap"), startup


def plant_pace(path: Path) -> float:
    """Sim seconds per wall second from the plant's tick records, after the first 10 %."""
    from autopilot.msgs import PlantTick
    from gcs_tools.mcap_files import McapLog

    ticks = [PlantTick.FromString(m.data) for _, topic, m in McapLog(path).messages() if topic == "plant/tick"]
    a, b = ticks[len(ticks) // 10], ticks[-1]
    return (b.stamp_ns - a.stamp_ns) / (b.wall_ns - a.wall_ns)


def ceiling(followers: int, duration_s: float) -> float:
    """Sim seconds per wall second of the in-process simulator on the swarm's formation."""
    from gcs_tools.swarm import formation_doc
    from sitl_plant.scenario import build
    from sitl_plant.study.simulator import simulate

    doc = formation_doc("paper-line", followers)
    doc["duration_s"] = float(duration_s)
    scn = build(doc)
    t0 = time.perf_counter()
    simulate(scn)
    return duration_s / (time.perf_counter() - t0)
