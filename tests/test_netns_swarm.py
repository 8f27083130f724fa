"""A swarm that spans hosts through a zenoh router (README, "Beyond one machine"): two network
namespaces joined by a veth pair stand for two hosts. Namespace A (the plant host, 10.213.N.1)
runs the plant, its zenoh session in router mode listening on the veth address only; namespace B
(a boat, 10.213.N.2) runs the virtual leader and one follower autopilot, each a zenoh peer that
connects to tcp/10.213.N.1:PORT. Nothing else joins them: zenoh crosses the veth, and the
leader's MAVLink telemetry to the follower stays inside B (both boats' autopilots on one host,
on B's loopback). The test makes and removes the namespaces itself, and skips where
``ip netns add`` is not permitted (not root, no CAP_SYS_ADMIN, a container without netns)."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess

import pytest

from conftest import cli
from plantproc import _wait_line, stop
from swarmproc import follower_log_metrics, leader_and_follower

SLOT_M = 5.0
DURATION_S = 60.0  # sim seconds, lockstep: the practical law settles within ~20 s (paper-line)
PORT = 7447


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=20, check=check)


@pytest.fixture
def two_hosts():
    """(namespace A, its address, namespace B): a veth pair between two fresh namespaces."""
    if shutil.which("ip") is None:
        pytest.skip("no ip command (iproute2): cannot make network namespaces")
    tag = f"{os.getpid() % 100000}"
    ns_a, ns_b = f"usv-plant-{tag}", f"usv-boat-{tag}"
    net = f"10.213.{os.getpid() % 250}"
    made = []
    try:
        probe = _ip("netns", "add", ns_a, check=False)
        if probe.returncode != 0:
            pytest.skip(f"network namespaces not permitted here (ip netns add: {probe.stderr.strip()})")
        made.append(ns_a)
        _ip("netns", "add", ns_b)
        made.append(ns_b)
        _ip("link", "add", f"va{tag}", "type", "veth", "peer", "name", f"vb{tag}")
        for ns, dev, host in ((ns_a, f"va{tag}", 1), (ns_b, f"vb{tag}", 2)):
            _ip("link", "set", dev, "netns", ns)
            _ip("-n", ns, "addr", "add", f"{net}.{host}/24", "dev", dev)
            _ip("-n", ns, "link", "set", dev, "up")
            _ip("-n", ns, "link", "set", "lo", "up")
        yield ns_a, f"{net}.1", ns_b
    finally:
        for ns in made:  # deleting a namespace deletes its end of the veth, and so the pair
            _ip("netns", "del", ns, check=False)
        if made and _ip("link", "show", f"va{tag}", check=False).returncode == 0:  # a pair never moved
            _ip("link", "del", f"va{tag}", check=False)


def _in(ns: str, *argv: str) -> subprocess.Popen:
    return subprocess.Popen(["ip", "netns", "exec", ns, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_plant_and_boats_on_two_hosts_through_a_zenoh_router(tmp_path, two_hosts):
    ns_a, addr_a, ns_b = two_hosts
    _, _, logs, lead, foll = leader_and_follower(tmp_path, pacing="lockstep", slot_m=SLOT_M)
    router = f"tcp/{addr_a}:{PORT}"
    for cfg in (lead, foll):  # each boat's autopilot connects to the plant host's router
        text = cfg.read_text()
        cfg.write_text(text.replace(text.split('[zenoh]\nendpoint = "', 1)[1].split('"', 1)[0], router, 1))
        assert f'endpoint = "{router}"' in cfg.read_text()
    # the plant says "ready" once the autopilots are alive (--wait-autopilots): start them after it
    plant = _in(ns_a, cli("usv-plant"), "--scenario", "paper-line", "--pacing", "lockstep", "--duration",
                f"{DURATION_S:g}", "--zenoh", router, "--zenoh-mode", "router", "--wait-autopilots", "1",
                "--wait-relays", "--wait-timeout", "60", "--mcap", str(logs / "plant.mcap"))
    aps = []
    try:
        for cfg in (lead, foll):
            aps.append(_in(ns_b, cli("usv-autopilot"), "--config", str(cfg)))
            _wait_line(aps[-1], "ready", 30)
        _wait_line(plant, "ready", 60)  # a follower and the leader's relay alive, seen across the veth
        _wait_line(aps[-1], "leader heard", 60, stream="stderr")  # MAVLink, leader -> follower, in B
        _, plant_err = plant.communicate(timeout=120)
    finally:
        rcs = [stop(p, signal.SIGTERM)[0] for p in aps]
        if plant.poll() is None:
            stop(plant, signal.SIGINT)
    assert plant.returncode == 0, plant_err[-2000:]
    assert "lockstep timeouts 0" in plant_err, plant_err[-2000:]  # every tick answered across the veth
    assert rcs == [0, 0]
    m, s = follower_log_metrics(logs / "autopilot-2.mcap", 2, SLOT_M, math.pi / 2)
    # state crossed A -> B at 50 Hz of sim time, and commands B -> A: the follower settled in its slot
    assert len(s["t"]) >= 0.95 * 50 * DURATION_S and s["t"][0] < 1.0, (len(s["t"]), s["t"][:3])
    assert abs(s["dist"][-1] - SLOT_M) < 0.1 and m["rms_distance_m"] < 0.05, m
    from autopilot.msgs import VesselState

    from plantproc import read_mcap

    msgs, _ = read_mcap(logs / "plant.mcap")
    applied = [d for t, _, d in msgs if t == "usv/2/cmd_applied"]
    assert applied, "the plant recorded the commands it applied"
    last = VesselState.FromString([d for t, _, d in msgs if t == "usv/2/state"][-1])
    assert math.hypot(last.u_ms, last.v_ms) > 1.0, "the follower's hull moves with the formation (~2 m/s)"
