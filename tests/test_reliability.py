"""The reliability suite (issue 13 item 2), against real processes on loopback: a real-time plant,
a virtual leader and a signed follower; bounded in time and count (a longer soak with
USV_SOAK_FRAMES=N). After each attack: the process alive, no non-finite or out-of-limit
command, parameters unchanged, every rejection counted by reason, the loop never stopped, and
the follower back in its slot on its own."""

import hashlib
import math
import os
import signal
import socket
import time

import numpy as np

from mavlink_fuzz import frames
from plantproc import free_port, start_plant, stop
from swarmproc import leader_and_follower, start_autopilot

FRAMES = int(os.environ.get("USV_SOAK_FRAMES", "100000"))  # per vessel, over its two MAVLink ports
SOURCES = 16  # sockets the fuzz comes from (each under udp_guard's per-source rate)
RATE_HZ = 6000.0  # frames/s in all
SLOT_M = 5.0
BACK_IN_SLOT_M = 0.1  # |distance error| over the last 3 s after the recovery window: the slot held again
RECOVERY_S = 25.0  # wall seconds after the fuzz ends (leader-lost failsafe, then re-acquisition)
# The loop under fuzz: real time skips a late deadline (counted, no catch-up burst) but never
# stalls. On this 2-core machine with the fuzzer itself in the same box, it kept ~90 % of its
# ticks; below 80 %, or one gap as long as a leader-lost timeout (0.5 s), is a loop in trouble.
MIN_TICK_SHARE = 0.8
MAX_GAP_S = 0.5


def _digest(path) -> str | None:
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else None


def _fuzz(ports: list[int], pool: list[bytes], total: int) -> int:
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(SOURCES)]
    sent, t0 = 0, time.monotonic()
    try:
        while sent < total:
            frame = pool[sent % len(pool)]
            port = ports[0] if sent % 5 < 3 else ports[1]  # 60 % to the GCS port, 40 % to the leader port
            socks[sent % SOURCES].sendto(frame, ("127.0.0.1", port))
            sent += 1
            ahead = sent / RATE_HZ - (time.monotonic() - t0)
            if ahead > 0.005:
                time.sleep(ahead)
    finally:
        for s in socks:
            s.close()
    return sent


def test_a_signed_follower_under_100k_fuzzed_frames_stays_safe_and_returns_to_its_slot(tmp_path):
    from autopilot.msgs import ActuatorCommand, ControllerStatus
    from gcs_tools.mcap_files import McapLog

    gcs = free_port()
    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, slot_m=SLOT_M,
                                                        follower_endpoints=(f"udpin:127.0.0.1:{gcs}",))
    key = tmp_path / "key.txt"
    key.write_text("correct horse battery staple\n")
    for vessel in (lead, foll):  # a signed formation: the leader signs its telemetry, the follower checks it
        vessel.write_text(vessel.read_text().replace("[zenoh]", f'signing_key_file = "{key}"\n[zenoh]'))
    pool = frames(seed=13, count=min(FRAMES, 8000), src_sysids=(255, 1, 3, 2), target_sysids=(0, 2, 3, 255))
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = [start_autopilot(lead), start_autopilot(foll)]
    params = logs / "params-2.json"
    try:
        time.sleep(8.0)
        before = _digest(params)
        fuzz_start = time.time_ns()
        sent = _fuzz([gcs, peer], pool, FRAMES)
        fuzz_end = time.time_ns()
        assert all(p.poll() is None for p in (plant, *aps)), "every process alive after the fuzz"
        assert _digest(params) == before, "parameters unchanged (no valid set was sent)"
        time.sleep(RECOVERY_S)
    finally:
        rcs = [stop(a, signal.SIGINT)[0] for a in aps]
        stop(plant, signal.SIGINT)
    assert rcs == [0, 0] and sent == FRAMES
    lg = McapLog(logs / "autopilot-2.mcap")
    cmds = [ActuatorCommand.FromString(m.data) for _, _, m in lg.messages({"usv/2/cmd"})]
    limits = lg.metadata["params"]  # read with the messages
    tau_u_max, tau_r_max = float(limits["TAU_U_MAX_N"]), float(limits["TAU_R_MAX_NM"])
    assert cmds and all(math.isfinite(c.tau_u_n) and math.isfinite(c.tau_r_nm) for c in cmds)
    assert all(abs(c.tau_u_n) <= tau_u_max and abs(c.tau_r_nm) <= tau_r_max for c in cmds)
    status = [(m.log_time, ControllerStatus.FromString(m.data)) for _, _, m in lg.messages({"usv/2/status"})]
    during = [t for t, _ in status if fuzz_start <= t <= fuzz_end]
    gaps_s = np.diff(np.array(during)) * 1e-9
    assert len(during) >= MIN_TICK_SHARE * 50.0 * (fuzz_end - fuzz_start) * 1e-9 and gaps_s.max() < MAX_GAP_S, \
        f"the 50 Hz loop went on during the fuzz ({len(during)} ticks, longest gap {gaps_s.max():.3f} s)"
    last = [s for t, s in status if t > status[-1][0] - 3e9]
    err = max(abs(s.dist_m - SLOT_M) for s in last)
    assert err < BACK_IN_SLOT_M and not any(s.failsafe for s in last), f"back in the slot: |e| {err:.3f} m"
    counters = {k: int(v) for k, v in lg.metadata["counters"].items()}
    screened = sum(counters.get(k, 0) for k in ("kernel_dropped", "ignored_frames", "screened_malformed"))
    assert screened > 0.5 * FRAMES, counters  # noise, truncations and what no one on board reads: never parsed
    assert counters.get("rejected_input", 0) > 0.005 * FRAMES, counters  # bad CRCs of frames it reads
    assert counters.get("unsigned_refused", 0) > 100, counters  # unsigned PARAM_SET / COMMAND_* / SET_MODE ...
    assert counters.get("dropped_wrong_target", 0) > 100, counters
    print(f"{sent} frames in {(fuzz_end - fuzz_start) * 1e-9:.1f} s; counters {counters}")


def _garbage_on_every_key(port: int, seconds: float, rng) -> int:
    """Random bytes, in the right typed envelope and in none, on every key the swarm uses."""
    from autopilot.zenoh_link import payload_encoding
    from plantproc import zenoh_session

    keys = {"usv/2/state": "VesselState", "usv/1/state": "VesselState", "usv/2/cmd": "ActuatorCommand",
            "usv/1/cmd": "ActuatorCommand", "usv/2/status": "ControllerStatus", "sim/clock": "SimClock"}
    s = zenoh_session(port)
    pubs = [s.declare_publisher(k, encoding=payload_encoding(t)) for k, t in keys.items()]
    pubs += [s.declare_publisher(k) for k in keys]
    sent, end = 0, time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            for p in pubs:
                p.put(bytes(rng.integers(0, 256, int(rng.integers(0, 120)), dtype=np.uint8)))
                sent += 1
            time.sleep(0.01)
    finally:
        s.close()
    return sent


def _failsafe_spans(status, t0_ns: int, t1_ns: int) -> list[float]:
    """Wall times (s after t0) of the status ticks with failsafe set, between t0 and t1."""
    return [(t - t0_ns) * 1e-9 for t, s in status if t0_ns <= t <= t1_ns and s.failsafe]


def test_zenoh_garbage_on_every_key_and_frozen_processes_fail_safe_and_recover(tmp_path):
    """Random payloads on every key, typed and untyped; then the leader and then the plant frozen
    (SIGSTOP) for 2 s: the follower enters its leader-lost failsafe within FS_LEAD_TMO_S (+ one
    telemetry period), leaves it on its own after SIGCONT, and ends in its slot."""
    from autopilot.msgs import ActuatorCommand, ControllerStatus
    from gcs_tools.mcap_files import McapLog

    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, slot_m=SLOT_M)
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = [start_autopilot(lead), start_autopilot(foll)]
    marks = {}
    try:
        time.sleep(6.0)
        sent = _garbage_on_every_key(zport, 6.0, np.random.default_rng(5))
        time.sleep(4.0)
        for name, proc in (("leader", aps[0]), ("plant", plant)):
            marks[name] = time.time_ns()
            os.kill(proc.pid, signal.SIGSTOP)
            time.sleep(2.0)
            os.kill(proc.pid, signal.SIGCONT)
            marks[name + "_cont"] = time.time_ns()
            time.sleep(6.0)
        time.sleep(RECOVERY_S - 12.0)
        assert all(p.poll() is None for p in (plant, *aps))
    finally:
        rcs = [stop(a, signal.SIGINT)[0] for a in aps]
        stop(plant, signal.SIGINT)
    assert rcs == [0, 0]
    lg = McapLog(logs / "autopilot-2.mcap")
    cmds = [ActuatorCommand.FromString(m.data) for _, _, m in lg.messages({"usv/2/cmd"})]
    assert cmds and all(math.isfinite(c.tau_u_n) and math.isfinite(c.tau_r_nm) for c in cmds)
    status = [(m.log_time, ControllerStatus.FromString(m.data)) for _, _, m in lg.messages({"usv/2/status"})]
    on = _failsafe_spans(status, marks["leader"], marks["leader_cont"])
    assert on and on[0] <= 1.0 + 0.2, f"leader-lost failsafe within FS_LEAD_TMO_S (1 s) + 0.2 s: {on[:1]}"
    after = _failsafe_spans(status, marks["leader_cont"] + 3_000_000_000, marks["plant"])
    assert not after, "left on its own within 3 s of the leader's return"
    last = [s for t, s in status if t > status[-1][0] - 3e9]
    err = max(abs(s.dist_m - SLOT_M) for s in last)
    assert err < BACK_IN_SLOT_M and not any(s.failsafe for s in last), f"back in the slot: |e| {err:.3f} m"
    counters = {k: int(v) for k, v in lg.metadata["counters"].items()}
    plant_counters = McapLog(logs / "plant.mcap")
    list(plant_counters.messages({"plant/tick"}))
    pc = plant_counters.metadata["counters"]
    assert int(pc.get("rejected_wrong_type", 0)) > 0 and int(pc.get("rejected_parse", 0)) > 0, pc
    assert counters.get("rejected_wrong_type", 0) > 0 and counters.get("rejected_state", 0) > 0, counters
    print(f"{sent} zenoh payloads; follower counters {counters}; plant {dict(pc)}")
