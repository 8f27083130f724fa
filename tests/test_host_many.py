"""Several vessels in one autopilot process (autopilot/host_many.py, usv-swarm --host-many K).

Lockstep is deterministic, so the same swarm with the followers two to a process must fly
exactly as with one process each: the same metrics to the last bit, every vessel its own MCAP
and its own MAVLink vehicle on the ground station's port.
"""

from __future__ import annotations

import json
import os
import subprocess
import time

import pytest
from pymavlink import mavutil

from conftest import ROOT, cli
from test_swarm import _swarm

N = 4


def _metrics(log):
    return json.loads((log / "metrics.json").read_text())["vessels"]


def test_host_many_flies_exactly_as_one_process_per_vessel(tmp_path):
    one, log1 = _swarm(tmp_path / "one", "--lockstep", "--duration", "30", "-n", str(N))
    many, log2 = _swarm(tmp_path / "many", "--lockstep", "--duration", "30", "-n", str(N), "--host-many", "2")
    assert one.returncode == 0, one.stderr[-3000:]
    assert many.returncode == 0, many.stdout[-2000:] + many.stderr[-3000:]
    pids = json.loads((log2 / "pids.json").read_text())
    assert sorted(k for k in pids if k.startswith("autopilot")) == ["autopilot 1", "autopilots 2-3", "autopilots 4-5"]
    assert sorted(x.name for x in log2.glob("autopilot-*.mcap")) == [f"autopilot-{i}.mcap" for i in range(1, N + 2)]
    m1, m2 = _metrics(log1), _metrics(log2)
    assert m1.keys() == m2.keys() and len(m2) == N
    for vid in m1:
        for key in ("rms_distance_m", "rms_angle_rad", "settle_distance_s", "peak_u", "peak_tau_r", "tv_tau_u"):
            assert m2[vid][key] == m1[vid][key], (vid, key, m1[vid][key], m2[vid][key])
        assert m2[vid]["rms_distance_m"] < 0.05
    lines = [ln for ln in many.stdout.splitlines() if ln.strip() and ln.split()[0].isdigit()]
    assert len(lines) == N and all(ln.rstrip().endswith("yes") for ln in lines), many.stdout
    log_text = (log2 / "autopilots-2-3.log").read_text()
    assert "loop-2" in log_text and "loop-3" in log_text, "each line says which vessel spoke"


def test_each_hosted_vessel_is_its_own_mavlink_vehicle(tmp_path):
    from plantproc import free_port, tcp_base_port

    gcs = free_port()
    log = tmp_path / "run"
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port", str(gcs),
                           "--zenoh-port", str(free_port()), "--tcp-port", str(tcp_base_port()),
                           "--peer-base-port", str(21000 + (os.getpid() % 500) * 40),
                           "-n", str(N), "--host-many", str(N), "--duration", "25"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs}", source_system=255)
        seen: dict[int, int] = {}
        end = time.monotonic() + 60
        while time.monotonic() < end and len({s for s, n in seen.items() if n >= 2}) < N + 1:
            msg = m.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
            if msg is not None:
                seen[msg.get_srcSystem()] = seen.get(msg.get_srcSystem(), 0) + 1
        assert {s for s, n in seen.items() if n >= 2} == set(range(1, N + 2)), seen
        # and each hosted vessel reads its own GCS endpoint (in real time the loop thread reads it)
        for sid in range(2, N + 2):  # to every vessel heard, as a ground station does; each answers its own
            m.mav.param_request_read_send(sid, 1, b"FORM_DIST_M", -1)
        answered = set()
        end = time.monotonic() + 10
        while time.monotonic() < end and len(answered) < N:
            msg = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
            if msg is not None and msg.param_id == "FORM_DIST_M":
                answered.add(msg.get_srcSystem())
        m.close()
        assert answered == set(range(2, N + 2)), answered
    finally:
        out, err = sw.communicate(timeout=120)
    assert sw.returncode == 0, err[-6000:]
    pids = json.loads((log / "pids.json").read_text())
    assert f"autopilots 2-{N + 1}" in pids
    # one thread serves the hosted loops (tick_scheduler.py): vessel i's deadlines are the first
    # one's + i T / N, to the microsecond, at every tick both served
    period_ns = 20_000_000
    deadlines = [_deadlines(log / f"autopilot-{v}.mcap") for v in range(2, N + 2)]
    for i, d in enumerate(deadlines):
        common = sorted(d.keys() & deadlines[0].keys())
        assert len(common) > 20 * 50 * 0.8, f"vessel {i + 2}: {len(common)} ticks in common"
        offsets = {d[k] - deadlines[0][k] for k in common}
        assert max(abs(o - i * period_ns // N) for o in offsets) < 1_000, (i, sorted(offsets)[:5])


def _deadlines(path) -> dict[int, int]:
    """tick index -> deadline (ns) of each loop tick a vessel recorded."""
    from autopilot.msgs import ControllerStatus
    from gcs_tools.mcap_files import McapLog

    out = {}
    for _, topic, m in McapLog(path).messages():
        if topic.endswith("/status"):
            st = ControllerStatus.FromString(m.data)
            out[st.tick] = st.deadline_ns
    return out


@pytest.mark.parametrize("extra, message", [
    (["--sysid", "7"], "--host-many takes vessel files only"),
])
def test_host_many_refuses_overrides(tmp_path, extra, message):
    r = subprocess.run([cli("usv-autopilot"), "--host-many", str(tmp_path / "a.toml"), *extra], capture_output=True,
                       text=True)
    assert r.returncode == 2 and message in r.stderr, r.stderr


def test_host_many_checks_every_file_and_their_sysids(tmp_path):
    from swarmproc import write_vessel_config

    a = write_vessel_config(tmp_path / "a.toml", 2, "follower", ["udpin:127.0.0.1:15001"], 7447, "realtime", tmp_path, {})
    b = write_vessel_config(tmp_path / "b.toml", 3, "follower", ["udpin:127.0.0.1:15002"], 7447, "realtime", tmp_path, {})
    same = write_vessel_config(tmp_path / "c.toml", 2, "follower", ["udpin:127.0.0.1:15003"], 7447, "realtime",
                               tmp_path / "c", {})
    bad = tmp_path / "bad.toml"
    bad.write_text(a.read_text().replace("rate_hz = 50.0", "rate_hz = 5000.0"))

    def check(*files):
        return subprocess.run([cli("usv-autopilot"), "--host-many", *map(str, files), "--check-config"],
                              capture_output=True, text=True)

    ok = check(a, b)
    assert ok.returncode == 0 and "2 vessels ok (sysids 2, 3)" in ok.stdout, ok.stderr
    dup = check(a, same)
    assert dup.returncode == 2 and "vehicle.sysid 2 is also" in dup.stderr, dup.stderr
    r = check(a, bad)
    assert r.returncode == 2 and f"{bad}: loop.rate_hz: 5000.0 outside" in r.stderr, r.stderr
