"""Start a small SITL formation of real processes for tests: plant, virtual leader, followers."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from conftest import cli
from plantproc import _wait_line, free_port, stop


def write_vessel_config(path: Path, sysid: int, role: str, endpoints: list[str], zenoh_port: int, pacing: str,
                        log_dir: Path, params: dict, rate_hz: float = 50.0) -> Path:
    eps = ", ".join(f'"{e}"' for e in endpoints)
    extra = "\n".join(f"{k} = {v!r}" for k, v in params.items())
    path.write_text(f"""[vehicle]
sysid = {sysid}
role = "{role}"
arm_on_start = true
[state]
fix_type = "rtk_fixed"
[mavlink]
endpoints = [{eps}]
[zenoh]
endpoint = "tcp/127.0.0.1:{zenoh_port}"
[loop]
rate_hz = {rate_hz!r}
pacing = "{pacing}"
[paths]
log_dir = "{log_dir}"
param_file = "{log_dir}/params-{sysid}.json"
[geodesy]
origin_lat_deg = 59.4370
origin_lon_deg = 10.4790
[params]
{extra}
""")
    return path


def start_autopilot(config: Path) -> subprocess.Popen:
    p = subprocess.Popen([cli("usv-autopilot"), "--config", str(config)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    _wait_line(p, "ready", 30)
    return p


def start_autopilots(configs) -> list[subprocess.Popen]:
    """start_autopilot for each file; if one fails to start, the ones already started are stopped
    (a failed start must not leave processes behind)."""
    started: list[subprocess.Popen] = []
    try:
        for c in configs:
            started.append(start_autopilot(c))
    except BaseException:
        for p in started:
            stop(p)
        raise
    return started


def line_formation(tmp_path: Path, pacing: str = "lockstep", rate_hz: float = 50.0):
    """Configs for paper-line: virtual leader 1, followers 2 (starboard) and 3 (port)."""
    zport = free_port()
    peer = {2: free_port(), 3: free_port()}
    gcs = free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    cfgs = {1: write_vessel_config(tmp_path / "v1.toml", 1, "virtual-leader",
                                   [f"udpout:127.0.0.1:{gcs}"] + [f"udpout:127.0.0.1:{p}" for p in peer.values()],
                                   zport, pacing, logs, {}, rate_hz)}
    for vid, ang in ((2, 90.0), (3, -90.0)):
        cfgs[vid] = write_vessel_config(tmp_path / f"v{vid}.toml", vid, "follower",
                                        [f"udpout:127.0.0.1:{gcs}", f"udpin:127.0.0.1:{peer[vid]}"], zport, pacing,
                                        logs, {"FORM_DIST_M": 5.0, "FORM_ANG_DEG": ang}, rate_hz)
    return zport, cfgs, logs


def follower_log_metrics(path: Path, vid: int, dist_d: float, angle_d: float) -> tuple[dict, dict]:
    """metrics.json-style numbers of one follower from its autopilot MCAP, plus the raw series."""
    from autopilot.msgs import ActuatorCommand, ControllerStatus, VesselState
    from gcs_tools.mcap_files import McapLog
    from sitl_plant.metrics import vessel_metrics

    st, sin, cmd = {}, {}, {}
    for _, topic, m in McapLog(path).messages():  # a killed process's log too (no index needed)
        if topic == f"usv/{vid}/status":
            s = ControllerStatus.FromString(m.data)
            st[s.tick] = s
        elif topic == f"usv/{vid}/state_in":
            s = VesselState.FromString(m.data)
            sin[s.tick] = s
        elif topic == f"usv/{vid}/cmd":
            c = ActuatorCommand.FromString(m.data)
            cmd[c.state_tick] = c
    ticks = sorted(set(st) & set(sin))
    t = np.array([sin[k].stamp_ns * 1e-9 for k in ticks])
    dist = np.array([st[k].dist_m for k in ticks])
    ang = np.array([st[k].angle_rad for k in ticks])
    state = np.array([[sin[k].x_n_m, sin[k].y_e_m, sin[k].psi_rad, sin[k].u_ms, sin[k].v_ms, sin[k].r_rads] for k in ticks])
    tau = np.array([[st[k].tau_u_n, st[k].tau_r_nm] for k in ticks])
    ok = np.isfinite(dist)
    series = {"t": t, "dist": dist, "state": state, "tau": tau, "mode": np.array([cmd[k].mode if k in cmd else 0 for k in ticks]),
              "leader_age_s": np.array([st[k].leader_age_ns * 1e-9 for k in ticks])}
    return vessel_metrics(t[ok], dist[ok], ang[ok], dist_d, angle_d, state[ok], tau[ok]), series


def leader_and_follower(tmp_path: Path, pacing: str = "realtime", gcs_port: int | None = None, slot_m: float = 5.0,
                        follower_endpoints: tuple[str, ...] = ()) -> tuple[int, int, Path, Path, Path]:
    """A virtual leader (sysid 1) and a follower (2) in its slot (slot_m, 90 deg), written to
    tmp_path: the leader's telemetry goes to the follower's udpin "peer" port (and both send to
    gcs_port when given). Returns (zenoh port, peer port, log dir, leader file, follower file)."""
    zport, peer = free_port(), free_port()
    logs = tmp_path / "logs"
    logs.mkdir(exist_ok=True)
    gcs = [f"udpout:127.0.0.1:{gcs_port}"] if gcs_port else []
    lead = write_vessel_config(tmp_path / "v1.toml", 1, "virtual-leader", [*gcs, f"udpout:127.0.0.1:{peer}"], zport,
                               pacing, logs, {})
    foll = write_vessel_config(tmp_path / "v2.toml", 2, "follower", [f"udpin:127.0.0.1:{peer}", *gcs, *follower_endpoints],
                               zport, pacing, logs, {"FORM_DIST_M": slot_m, "FORM_ANG_DEG": 90.0})
    return zport, peer, logs, lead, foll
