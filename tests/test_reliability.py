"""The reliability suite (issue 13 item 2), against real processes on loopback: a real-time plant,
a virtual leader and a signed follower; bounded in time and count (a longer soak with
USV_SOAK_FRAMES=N). After each attack: the process alive, no non-finite or out-of-limit
command, parameters unchanged, every rejection counted by reason, the loop never stopped, and
the follower back in its slot on its own.

Dead and frozen processes: a follower SIGSTOPed, and one killed and restarted (the plant holds
the silent vessel at zero thrust after cmd_timeout_s; the follower resumes or re-arms on its
own); the leader SIGSTOPed through the continue failsafe into the hold. Full and read-only log
disks are in test_hostile_processes.py."""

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


# --- a follower frozen, and a follower killed and restarted ---------------------------------
SETTLE_S = 18.0  # wall s from the follower's start to its slot held (paper-line, real time: ~16 s measured)
OUTAGE_S = 2.5  # the follower silent: 5x the plant's cmd_timeout_s (0.5 s in paper-line)
CMD_TIMEOUT_S = 0.5
BACK_S = 20.0  # wall s after the outage for the slot to be held again


class GcsBeats:
    """A GCS on a udpin port: the follower's HEARTBEAT (system_status, armed) and STATUSTEXT, with
    the wall time (ns) they arrived."""

    def __init__(self, port: int, sysid: int = 2) -> None:
        import threading

        from pymavlink import mavutil

        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, dialect="common")
        self.sysid, self.beats, self.texts = sysid, [], []
        self.halt = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        from pymavlink.dialects.v20 import common as mav

        while not self.halt.is_set():
            m = self.conn.recv_match(type=["HEARTBEAT", "STATUSTEXT"], blocking=True, timeout=0.2)
            if m is None or m.get_srcSystem() != self.sysid:
                continue
            if m.get_type() == "HEARTBEAT":
                self.beats.append((time.time_ns(), m.system_status, bool(m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)))
            else:
                self.texts.append((time.time_ns(), m.text))

    def close(self) -> None:
        self.halt.set()
        self.thread.join(2)
        self.conn.close()


def _plant_applied(plant_mcap, vid: int = 2):
    """(wall ns, sim ns, stale, seq of the held command, tau_u, tau_r) per plant tick."""
    from autopilot.msgs import ActuatorCommand, CommandMode
    from gcs_tools.mcap_files import McapLog

    out = []
    for _, _, m in McapLog(plant_mcap).messages({f"usv/{vid}/cmd_applied"}):
        c = ActuatorCommand.FromString(m.data)
        out.append((m.log_time, m.publish_time, c.mode == CommandMode.COMMAND_MODE_STOP, c.seq, c.tau_u_n, c.tau_r_nm))
    return out


def _check_held_safe(applied, silent_ns: int, back_ns: int) -> float:
    """The plant zeroes a silent vessel's thrust cmd_timeout_s (sim time) after the last command
    it took, and holds it zero until the autopilot speaks again; returns that delay (sim s).
    Judged in the plant's sim time, tick to tick: a plant the loaded machine slows down runs
    its timeout in sim time as well."""
    assert all(math.isfinite(u) and math.isfinite(r) for *_, u, r in applied), "no non-finite applied command"
    k = next((i for i, a in enumerate(applied) if a[2] and a[0] > silent_ns), None)
    assert k is not None, "the plant never zeroed the silent vessel's command"
    assert (applied[k][0] - silent_ns) * 1e-9 < 2.0, "zeroed promptly (wall time)"
    taken_ns = min(a[1] for a in applied[:k] if a[3] == applied[k][3] and not a[2])  # the last command, taken
    zeroed_s = (applied[k][1] - taken_ns) * 1e-9
    assert CMD_TIMEOUT_S <= zeroed_s <= CMD_TIMEOUT_S + 0.01, f"zeroed {zeroed_s:.3f} s (sim) after the last command"
    held = [a for a in applied[k:] if a[0] <= back_ns - 100_000_000]
    assert held and all(stop and u == 0.0 and r == 0.0 for _, _, stop, _, u, r in held), "held at zero while silent"
    resumed = [a[0] for a in applied[k:] if a[0] > back_ns and not a[2]]
    assert resumed and (resumed[0] - back_ns) * 1e-9 < 2.0, "the plant takes its commands again"
    return zeroed_s


def _check_follower_log(path, limits_from=None):
    """The follower's commands finite and within limits; (status [(log ns, status)], counters)."""
    from autopilot.msgs import ActuatorCommand, ControllerStatus
    from gcs_tools.mcap_files import McapLog

    lg = McapLog(path)
    cmds = [ActuatorCommand.FromString(m.data) for _, _, m in lg.messages({"usv/2/cmd"})]
    limits = (limits_from or lg).metadata["params"]
    tau_u_max, tau_r_max = float(limits["TAU_U_MAX_N"]), float(limits["TAU_R_MAX_NM"])
    assert cmds and all(math.isfinite(c.tau_u_n) and math.isfinite(c.tau_r_nm) for c in cmds)
    assert all(abs(c.tau_u_n) <= tau_u_max and abs(c.tau_r_nm) <= tau_r_max for c in cmds)
    status = [(m.log_time, ControllerStatus.FromString(m.data)) for _, _, m in lg.messages({"usv/2/status"})]
    return status, lg


def _check_back_in_slot(status, what: str, until_ns: int) -> float:
    """|e| < BACK_IN_SLOT_M and no failsafe over the 3 s before until_ns (the test's end)."""
    last = [s for t, s in status if until_ns - 3e9 < t < until_ns]
    err = max(abs(s.dist_m - SLOT_M) for s in last)
    assert err < BACK_IN_SLOT_M and not any(s.failsafe for s in last), f"{what}: back in the slot? |e| {err:.3f} m"
    return err


def _check_beats_recover(beats, since_ns: int, within_s: float, until_ns: int) -> None:
    """After since_ns the heartbeats are ACTIVE and armed again within within_s, and stay so until
    until_ns (the test's end, before it stops the processes: the leader stopped first is a
    leader lost to the follower)."""
    from pymavlink.dialects.v20 import common as mav

    after = [(t, st == mav.MAV_STATE_ACTIVE and armed) for t, st, armed in beats if since_ns < t < until_ns]
    assert after, "heartbeats after the outage"
    bad = [t for t, good in after if not good]
    if bad:
        late_s = (bad[-1] - since_ns) * 1e-9
        assert late_s < within_s, f"ACTIVE and armed again only {late_s:.1f} s after"
    assert after[-1][1], "ACTIVE and armed at the end"


LEADER, FOLLOWER = 0, 1  # which process _run_with_a_freeze stops


def _run_with_a_freeze(tmp_path, frozen: int, outage_s: float, follower_params: str = ""):
    """Plant, leader and follower in real time; after SETTLE_S the LEADER or FOLLOWER process is
    SIGSTOPped for outage_s, SIGCONTed, and runs BACK_S more. Every process alive to the end and
    exiting 0 (the follower stopped first: no leader lost at the end). Returns (logs dir, the GCS's
    beats and texts, stop, cont and end wall ns)."""
    gcs_port = free_port()
    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, "realtime", gcs_port, slot_m=SLOT_M)
    if follower_params:
        foll.write_text(foll.read_text().replace("[params]\n", "[params]\n" + follower_params))
    gcs = GcsBeats(gcs_port)
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = []
    try:
        aps = [start_autopilot(lead), start_autopilot(foll)]
        time.sleep(SETTLE_S)
        stop_ns = time.time_ns()
        os.kill(aps[frozen].pid, signal.SIGSTOP)
        time.sleep(outage_s)
        os.kill(aps[frozen].pid, signal.SIGCONT)
        cont_ns = time.time_ns()
        time.sleep(BACK_S)
        end_ns = time.time_ns()
        assert all(p.poll() is None for p in (plant, *aps)), "every process alive"
    finally:
        for p in aps:
            os.kill(p.pid, signal.SIGCONT) if p.poll() is None else None  # never leave one stopped
        rcs = [stop(a, signal.SIGINT)[0] for a in reversed(aps)]
        stop(plant, signal.SIGINT)
        gcs.close()
    assert rcs == [0, 0]
    return logs, gcs, stop_ns, cont_ns, end_ns


def test_a_frozen_follower_is_held_safe_by_the_plant_and_returns_to_its_slot(tmp_path):
    """SIGSTOP the follower for 2.5 s (5x the plant's cmd_timeout_s), then SIGCONT: the plant
    zeroes its thrust within cmd_timeout_s and holds it there while the follower is silent; the
    follower resumes on its own (any failsafe or stale-state alarm it raises on waking is left
    within 3 s, armed throughout), loses no log, never commands a non-finite value, and holds
    its slot again."""
    logs, gcs, stop_ns, cont_ns, end_ns = _run_with_a_freeze(tmp_path, FOLLOWER, OUTAGE_S)
    zeroed_s = _check_held_safe(_plant_applied(logs / "plant.mcap"), stop_ns, cont_ns)
    status, _ = _check_follower_log(logs / "autopilot-2.mcap")
    ticks = np.array([t for t, _ in status])
    before = ticks[ticks <= stop_ns]
    assert (stop_ns - before[-1]) * 1e-9 < 0.1, "no log lost: the last tick before the freeze is in the file"
    woke = ticks[ticks > cont_ns - 50_000_000]
    assert len(woke) and (woke[0] - cont_ns) * 1e-9 < 0.5, "the loop goes on after SIGCONT"
    assert not ((ticks > stop_ns + 50_000_000) & (ticks < cont_ns - 50_000_000)).any(), "no tick while frozen"
    late_fs = [t for t, s in status if s.failsafe and cont_ns + 3e9 < t < end_ns]
    assert not late_fs, f"failsafe left within 3 s of waking ({(late_fs[-1] - cont_ns) * 1e-9:.1f} s)"
    _check_beats_recover(gcs.beats, cont_ns, 3.0, end_ns)
    err = _check_back_in_slot(status, "after the freeze", end_ns)
    woke_fs = sum(s.failsafe for t, s in status if cont_ns <= t <= cont_ns + 3e9)
    print(f"zeroed {zeroed_s:.3f} s (sim) after the last command; {woke_fs} failsafe ticks on waking; "
          f"|e| {err:.3f} m at the end; "
          f"texts after: {[x for t, x in gcs.texts if cont_ns < t < end_ns]}")


def test_a_killed_follower_is_held_safe_and_its_restart_returns_to_the_slot(tmp_path):
    """kill -9 the follower, start it again 2.5 s later: the plant zeroes the dead vessel's thrust
    within cmd_timeout_s and holds it until the new process commands (a new epoch, taken at
    once); the killed run's MCAP loses <= 1 s (flush interval 0.25 s); the restarted follower
    passes its pre-arm checks and arms on its own, leaves any start-up failsafe on its own, never
    commands a non-finite value, and holds its slot again."""
    gcs_port = free_port()
    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, "realtime", gcs_port, slot_m=SLOT_M)
    gcs = GcsBeats(gcs_port)
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = []
    try:
        aps = [start_autopilot(lead), start_autopilot(foll)]
        time.sleep(SETTLE_S)
        kill_ns = time.time_ns()
        os.kill(aps[1].pid, signal.SIGKILL)
        aps[1].wait(10)
        time.sleep(OUTAGE_S)
        aps[1] = start_autopilot(foll)
        ready_ns = time.time_ns()
        time.sleep(BACK_S)
        end_ns = time.time_ns()
        assert all(p.poll() is None for p in (plant, *aps)), "every process alive"
    finally:
        rcs = [stop(a, signal.SIGINT)[0] for a in reversed(aps)]  # the follower first: no leader lost at the end
        stop(plant, signal.SIGINT)
        gcs.close()
    assert rcs == [0, 0]
    zeroed_s = _check_held_safe(_plant_applied(logs / "plant.mcap"), kill_ns, ready_ns)
    killed, klog = _check_follower_log(logs / "autopilot-2.mcap")
    lost_s = (kill_ns - killed[-1][0]) * 1e-9
    assert not klog.complete and 0.0 <= lost_s <= 1.0, f"{lost_s:.3f} s of log lost at the kill"
    status, _ = _check_follower_log(logs / "autopilot-2-r1.mcap")
    assert status[0][0] > kill_ns
    _check_beats_recover(gcs.beats, ready_ns, 5.0, end_ns)
    armed = [t for t, _, a in gcs.beats if t > ready_ns and a]
    assert armed, "the restarted follower armed on its own (arm_on_start, once its pre-arm checks passed)"
    late_fs = [t for t, s in status if s.failsafe and ready_ns + 5e9 < t < end_ns]
    assert not late_fs, "start-up failsafe left within 5 s"
    err = _check_back_in_slot(status, "after the restart", end_ns)
    print(f"zeroed {zeroed_s:.3f} s (sim) after the last command; {lost_s:.3f} s of log lost; armed "
          f"{(armed[0] - ready_ns) * 1e-9:.2f} s after ready; |e| {err:.3f} m at the end")


FS_LEAD_TMO_S, FS_GRACE_S = 1.0, 3.0  # the defaults
LEADER_OUTAGE_S = FS_LEAD_TMO_S + FS_GRACE_S + 1.5  # through the continue phase into the hold


def test_a_frozen_leader_engages_the_continue_failsafe_then_hold_and_the_follower_leaves_it_on_its_own(tmp_path):
    """FS_LEAD_ACT = 2 (continue), the leader SIGSTOPed for 5.5 s: the follower enters its
    leader-lost failsafe within FS_LEAD_TMO_S, tells the GCS (STATUSTEXT CRITICAL once,
    HEARTBEAT CRITICAL), flies on the leader's last motion for FS_GRACE_S and then holds; after
    SIGCONT it leaves the failsafe on its own ("leader back", ACTIVE) and holds its slot again.
    (test_zenoh_garbage_... covers the hold action with a 2 s freeze.)"""
    from autopilot.msgs import ActuatorCommand, CommandMode
    from pymavlink.dialects.v20 import common as mav

    logs, gcs, stop_ns, cont_ns, end_ns = _run_with_a_freeze(tmp_path, LEADER, LEADER_OUTAGE_S, "FS_LEAD_ACT = 2\n")
    status, lg = _check_follower_log(logs / "autopilot-2.mcap")
    assert lg.metadata["params"]["FS_LEAD_ACT"] == "2"
    # each transition at the first tick past its time (judged tick to tick, so a loop the loaded
    # machine stalls for a moment shifts the tick, not the verdict)
    ticks = [(t, s.failsafe) for t, s in status if stop_ns < t < cont_ns]
    on = [t for t, fs in ticks if fs]
    assert on, "the leader-lost failsafe engaged"
    last_off = max(t for t, fs in ticks if t < on[0] and not fs)
    entered_s = (on[0] - stop_ns) * 1e-9
    # the last fix came up to a telemetry period before the freeze: not early, not late
    assert entered_s >= FS_LEAD_TMO_S - 0.25 and (last_off - stop_ns) * 1e-9 <= FS_LEAD_TMO_S + 0.05, \
        f"failsafe {entered_s:.2f} s after the freeze"
    modes = [(m.log_time, ActuatorCommand.FromString(m.data).mode) for _, _, m in lg.messages({"usv/2/cmd"})]
    during = [(t, mode) for t, mode in modes if on[0] <= t < cont_ns]
    hold = [t for t, mode in during if mode == CommandMode.COMMAND_MODE_HOLD]
    assert hold, "held after the grace"
    last_cont = max(t for t, mode in during if t < hold[0])
    cont_s = (hold[0] - on[0]) * 1e-9
    assert cont_s >= FS_GRACE_S - 0.05 and (last_cont - on[0]) * 1e-9 <= FS_GRACE_S + 0.05, \
        f"continued on the last leader motion for {cont_s:.2f} s"
    assert all(mode == CommandMode.COMMAND_MODE_FORMATION for t, mode in during if t < hold[0]), "continue phase"
    assert all(mode == CommandMode.COMMAND_MODE_HOLD for t, mode in during if t >= hold[0]), "then hold"
    late = [t for t, s in status if s.failsafe and cont_ns + 3e9 < t < end_ns]
    assert not late, f"failsafe left within 3 s of the leader's return ({(late[-1] - cont_ns) * 1e-9:.1f} s)"
    texts = [(t, x) for t, x in gcs.texts if stop_ns < t < end_ns]
    assert sum(x == "FAILSAFE leader lost: CONTINUE" for _, x in texts) == 1, texts
    back = [t for t, x in texts if x.startswith("leader back")]
    assert len(back) == 1 and cont_ns < back[0] < cont_ns + 3e9, texts
    crit = [t for t, st, _ in gcs.beats if on[0] + 0.3e9 < t < cont_ns - 0.1e9]
    assert crit and all(st == mav.MAV_STATE_CRITICAL for t, st, _ in gcs.beats if t in crit), "HEARTBEAT CRITICAL"
    _check_beats_recover(gcs.beats, cont_ns, 3.0, end_ns)
    err = _check_back_in_slot(status, "after the leader's return", end_ns)
    print(f"failsafe {entered_s:.2f} s after the freeze, continued {cont_s:.2f} s then hold; left "
          f"{(back[0] - cont_ns) * 1e-9:.2f} s after SIGCONT; |e| {err:.3f} m at the end")
