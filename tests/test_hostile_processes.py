"""Issue 13 against real processes (plant, virtual leader, follower in lockstep; real zenoh on
loopback, real MAVLink UDP): spoofed leader fixes, killed and restarted autopilots."""

import functools
import json
import math
import os
import signal
import subprocess
import threading
import time

import numpy as np
from pymavlink import mavutil

from autopilot.msgs import CommandMode
from conftest import cli
from plantproc import free_port, start_plant, stop
from swarmproc import follower_log_metrics, leader_and_follower, start_autopilot, write_vessel_config

FAR_LAT_DEG, FAR_LON_DEG = -60.0, -150.0  # 16 000 km from the origin (59.437 N, 10.479 E) in its tangent plane
# sim-time windows (s) of the attack: short bursts (< FS_LEAD_TMO_S), then a sustained one
BURST_JUMP = (30.0, 30.6)  # the leader's position + 10 km north
BURST_FAR = (40.0, 40.6)  # a position ~15 000 km away
SUSTAINED = (50.0, 53.0)  # + 10 km north, for 3 s: two "leaders" disagree


class Spoofer(threading.Thread):
    """Reads the virtual leader's GLOBAL_POSITION_INT on the GCS port and, inside the attack
    windows, sends a forged copy with sysid 1 to the follower's leader port: same stamp (+1 ms),
    velocity and heading, another position. Collects the follower's STATUSTEXTs."""

    def __init__(self, gcs_port: int, target_port: int, follower: int) -> None:
        super().__init__(daemon=True)
        self.gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255, dialect="common")
        self.out = mavutil.mavlink_connection(f"udpout:127.0.0.1:{target_port}", source_system=1, source_component=1,
                                              dialect="common")
        self.follower = follower
        self.sent = 0
        self.texts: list[tuple[float, str]] = []  # (leader sim time when seen, text)
        self.t_s = 0.0
        self.halt = threading.Event()

    def _forge(self, m) -> None:
        t = m.time_boot_ms * 1e-3
        if BURST_FAR[0] <= t < BURST_FAR[1]:
            lat, lon = int(FAR_LAT_DEG * 1e7), int(FAR_LON_DEG * 1e7)
        elif BURST_JUMP[0] <= t < BURST_JUMP[1] or SUSTAINED[0] <= t < SUSTAINED[1]:
            lat, lon = m.lat + int(10_000.0 / 111_300.0 * 1e7), m.lon  # 10 km north
        else:
            return
        self.out.mav.global_position_int_send(m.time_boot_ms + 1, lat, lon, m.alt, m.relative_alt, m.vx, m.vy, m.vz,
                                              m.hdg)
        self.sent += 1

    def run(self) -> None:
        while not self.halt.is_set():
            m = self.gcs.recv_match(type=["GLOBAL_POSITION_INT", "STATUSTEXT"], blocking=True, timeout=0.2)
            if m is None:
                continue
            if m.get_type() == "STATUSTEXT" and m.get_srcSystem() == self.follower:
                self.texts.append((self.t_s, m.text))
            elif m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == 1:
                self.t_s = m.time_boot_ms * 1e-3
                self._forge(m)


def _window(s, lo, hi):
    return (s["t"] >= lo) & (s["t"] < hi)


def test_spoofed_leader_fixes_never_pull_a_follower_off_its_slot(tmp_path):
    """A 10 km jump and a position 15 000 km away, each for 0.6 s, leave the follower in its
    slot; 3 s of disagreement is the leader-lost failsafe (HOLD), never a pull, and the formation
    resumes when it ends. Each run of rejections is announced once, every rejection counted."""
    gcs_port = free_port()
    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, "lockstep", gcs_port)
    spoofer = Spoofer(gcs_port, peer, 2)
    spoofer.start()
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "70",
                        "--wait-autopilots", "1", ready=False)
    aps = [start_autopilot(lead), start_autopilot(foll)]
    try:
        _, err = plant.communicate(timeout=240)
    finally:
        rcs = [stop(a, signal.SIGTERM)[0] for a in aps]
        spoofer.halt.set()
        spoofer.join(2)
    assert plant.returncode == 0, err[-2000:]
    assert rcs == [0, 0]
    _, s = follower_log_metrics(logs / "autopilot-2.mcap", 2, 5.0, math.pi / 2)
    err_m = np.abs(s["dist"] - 5.0)
    formation = s["mode"] == CommandMode.COMMAND_MODE_FORMATION
    bursts = _window(s, 28.0, SUSTAINED[0])  # settled before the first burst, through both bursts
    assert formation[bursts].all(), "short bursts: no failsafe"
    assert np.nanmax(err_m[bursts]) < 0.05, np.nanmax(err_m[bursts])
    hold = (s["mode"] == CommandMode.COMMAND_MODE_HOLD) & (s["t"] > BURST_FAR[1])
    t_hold = s["t"][hold]
    assert len(t_hold) and SUSTAINED[0] + 1.0 - 0.15 <= t_hold[0] <= SUSTAINED[0] + 1.0 + 0.15, t_hold[:1]
    assert t_hold[-1] <= SUSTAINED[1] + 1.0 + 0.15, "failsafe ends FS_LEAD_TMO_S after the last rejection"
    attack = _window(s, SUSTAINED[0], SUSTAINED[1] + 1.2)
    north = s["state"][attack, 0]
    assert north.max() - s["state"][_window(s, 49.0, SUSTAINED[0]), 0].max() < 0.5, "no pull north, towards the spoof"
    assert formation[s["t"] > 64.0].all() and np.nanmax(err_m[s["t"] > 64.0]) < 0.1, "back in its slot"
    texts = [x for _, x in spoofer.texts]
    assert sum(x.startswith("leader fix rejected") for x in texts) == 3, texts  # one per run of rejections
    assert texts.count("leader fixes disagree: leader lost") == 1, texts
    assert sum(x.startswith("FAILSAFE leader lost") for x in texts) == 1, texts
    from mcap.reader import make_reader

    with open(logs / "autopilot-2.mcap", "rb") as f:
        counters = {m.name: m.metadata for m in make_reader(f).iter_metadata()}["counters"]
    assert int(counters["leader_jump"]) == spoofer.sent > 40, (counters, spoofer.sent)


def _wait_for(cond, timeout_s: float, what: str) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise TimeoutError(what)


def _status_ticks(path):
    from gcs_tools.mcap_files import McapLog

    lg = McapLog(path)
    return [m.log_time for _, topic, m in lg.messages({"usv/2/status"})], lg


def test_a_killed_then_restarted_autopilot_keeps_both_logs_and_both_are_reported(tmp_path):
    """SIGKILL a real-time follower, start it again: the killed run's MCAP is kept (a new file per
    start), loses at most a flush interval, and `usv-gcs report` and the swarm summary read both."""
    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, "realtime", free_port())
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = [start_autopilot(lead), start_autopilot(foll)]
    first = logs / "autopilot-2.mcap"
    try:
        _wait_for(lambda: len(_status_ticks(first)[0]) > 100, 30, "the follower logs")
        time.sleep(0.6)  # into a flush interval
        killed_at_ns = time.time_ns()
        os.kill(aps[1].pid, signal.SIGKILL)
        aps[1].wait(10)
        aps[1] = start_autopilot(foll)
        restarted_ns = time.time_ns()
        _wait_for(lambda: (logs / "autopilot-2-r1.mcap").exists() and
                  len(_status_ticks(logs / "autopilot-2-r1.mcap")[0]) > 100, 30, "the restarted follower logs")
    finally:
        rcs = [stop(a, signal.SIGINT)[0] for a in aps]
        stop(plant, signal.SIGINT)
    assert rcs[1] == 0
    # the plant takes the restarted autopilot's commands at once (a new epoch), not after its old seq
    from autopilot.msgs import ActuatorCommand
    from gcs_tools.mcap_files import McapLog

    plant_log = McapLog(logs / "plant.mcap")
    applied = [(m.log_time, ActuatorCommand.FromString(m.data).mode)
               for _, _, m in plant_log.messages({"usv/2/cmd_applied"})]
    after = [mode for t, mode in applied if t > restarted_ns + 500_000_000]
    # The defect guarded: the old epoch's seq locked the restarted autopilot out for ~30 s (every
    # applied command STOP). A starved real-time loop on a loaded machine may still let one
    # command go stale for a moment, so the bound is "held almost always", far from "never".
    held = sum(mode != CommandMode.COMMAND_MODE_STOP for mode in after) / max(len(after), 1)
    assert len(after) > 50 and held >= 0.9, f"held, not stale, 0.5 s after the restart ({held:.0%} held)"
    counters = plant_log.metadata["counters"]
    assert counters["new_epochs"] == "2" and "rejected_out_of_order" not in counters, counters
    ticks, killed = _status_ticks(first)
    assert not killed.complete and len(ticks) > 100, "the killed run's log is kept, read without its index"
    lost_s = (killed_at_ns - ticks[-1]) * 1e-9
    assert 0.0 <= lost_s < 0.35, f"{lost_s:.3f} s of log lost at the kill (flush interval 0.25 s)"
    ticks2, restarted = _status_ticks(logs / "autopilot-2-r1.mcap")
    assert restarted.complete and ticks2[0] > ticks[-1]
    rep = subprocess.run([cli("usv-gcs"), "report", str(logs), "--out", str(tmp_path / "report")],
                         capture_output=True, text=True, timeout=120)
    assert rep.returncode == 0, rep.stderr[-2000:]
    loop = json.loads((tmp_path / "report" / "metrics.json").read_text())["loop"]["2"]
    assert loop["process_starts"] == 2 and loop["log_complete"] is False
    assert loop["ticks"] > 0.95 * (len(ticks) + len(ticks2)), (loop["ticks"], len(ticks), len(ticks2))  # both runs
    from gcs_tools.swarm import summary_table

    table, _, _ = summary_table(logs, "paper-line")
    assert "sysid 2: 2 process start(s) joined" in table and "process killed" in table, table


def test_a_parameter_the_disk_refuses_leaves_the_gcs_link_alive(tmp_path):
    """The parameter file's directory turns into a plain file under a running autopilot: a
    PARAM_SET is echoed with the old value and an ERROR STATUSTEXT, and the link keeps answering
    (the reader thread used to die on the OSError, and the GCS link with it)."""
    from pymavlink.dialects.v20 import common as mav

    gcs_port = free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    pdir = tmp_path / "params"
    cfg = write_vessel_config(tmp_path / "v7.toml", 7, "follower", [f"udpout:127.0.0.1:{gcs_port}"], free_port(),
                              "realtime", logs, {"FORM_DIST_M": 5.0})
    cfg.write_text(cfg.read_text().replace(f'param_file = "{logs}/params-7.json"', f'param_file = "{pdir}/p.json"'))
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255, source_component=190,
                                     dialect="common")

    def recv(cond, timeout_s=5.0):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            m = gcs.recv_match(type=["PARAM_VALUE", "STATUSTEXT", "HEARTBEAT"], blocking=True, timeout=0.2)
            if m is not None and m.get_srcSystem() == 7 and cond(m):
                return m
        return None

    ap = start_autopilot(cfg)
    try:
        assert recv(lambda m: m.get_type() == "HEARTBEAT") is not None
        gcs.mav.param_set_send(7, 1, b"FORM_DIST_M", 6.0, mav.MAV_PARAM_TYPE_REAL32)
        assert recv(lambda m: m.get_type() == "PARAM_VALUE" and m.param_value == 6.0) is not None, "stored"
        import shutil

        shutil.rmtree(pdir)
        pdir.write_text("")  # no directory: saving raises an OSError, as root too
        texts = []
        gcs.mav.param_set_send(7, 1, b"FORM_DIST_M", 7.0, mav.MAV_PARAM_TYPE_REAL32)
        echo = recv(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "FORM_DIST_M"
                    or (m.get_type() == "STATUSTEXT" and texts.append((m.severity, m.text))))
        assert echo is not None and echo.param_value == 6.0, "the old value echoed: not applied"
        said = any("not stored" in t for _, t in texts) or \
            recv(lambda m: m.get_type() == "STATUSTEXT" and "not stored" in m.text, 2.0) is not None
        assert said, texts
        for _ in range(3):  # the link goes on answering
            gcs.mav.param_request_read_send(7, 1, b"FORM_DIST_M", -1)
            m = recv(lambda m: m.get_type() == "PARAM_VALUE" and m.param_id == "FORM_DIST_M")
            assert m is not None and m.param_value == 6.0
    finally:
        rc, err = stop(ap, signal.SIGINT)
        gcs.close()
    assert rc == 0, err[-2000:]
    assert "Traceback" not in err and "FORM_DIST_M: not stored" in err


def test_a_start_the_machine_refuses_is_one_line_and_an_exit_not_a_hang(tmp_path):
    """A log dir that cannot be created (under a plain file), and a MAVLink port already taken:
    exit 1 with one line, promptly (it used to traceback after zenoh was open, and hang)."""
    import socket

    (tmp_path / "plain").write_text("")
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", 0))
    cases = {"log dir": ([f"udpout:127.0.0.1:{free_port()}"], tmp_path / "plain" / "logs"),
             "port": ([f"udpin:127.0.0.1:{taken.getsockname()[1]}"], tmp_path / "logs")}
    try:
        for what, (endpoints, log_dir) in cases.items():
            cfg = write_vessel_config(tmp_path / "v.toml", 7, "follower", endpoints, free_port(), "realtime",
                                      log_dir, {})
            cfg.write_text(cfg.read_text().replace(f"{log_dir}/params-7.json", f"{tmp_path}/params-7.json"))
            t0 = time.monotonic()
            p = subprocess.run([cli("usv-autopilot"), "--config", str(cfg)], capture_output=True, text=True,
                               timeout=30)
            lines = [x for x in p.stderr.splitlines() if " INFO " not in x]
            assert p.returncode == 1 and len(lines) == 1 and "cannot start" in lines[0], (what, p.stderr[-2000:])
            assert time.monotonic() - t0 < 15, what
    finally:
        taken.close()


def _mount_small_tmpfs(path, size: str) -> bool:
    path.mkdir()
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True,
                       text=True)
    return p.returncode == 0


def _recv_from_follower(gcs, cond, timeout_s):
    """The first message from vessel 2 that meets cond within timeout_s, or None."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = gcs.recv_match(blocking=True, timeout=0.2)
        if m is not None and m.get_srcSystem() == 2 and cond(m):
            return m
    return None


def _follower_logging_to(tmp_path, disk):
    """A virtual leader logging to tmp_path/logs and a follower whose log dir is ``disk`` (its
    parameters beside the leader's), and the follower's GCS: (zenoh port, gcs, logs, lead, foll)."""
    zport, gcs_port, peer = free_port(), free_port(), free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255, dialect="common")
    lead = write_vessel_config(tmp_path / "v1.toml", 1, "virtual-leader", [f"udpout:127.0.0.1:{peer}"], zport,
                               "realtime", logs, {})
    foll = write_vessel_config(tmp_path / "v2.toml", 2, "follower",
                               [f"udpout:127.0.0.1:{gcs_port}", f"udpin:127.0.0.1:{peer}"], zport, "realtime", disk,
                               {"FORM_DIST_M": 5.0, "FORM_ANG_DEG": 90.0})
    foll.write_text(foll.read_text().replace(f"{disk}/params-2.json", f"{logs}/params-2.json"))
    return zport, gcs, logs, lead, foll


def test_a_full_log_disk_degrades_the_log_not_control(tmp_path):
    """The follower's log dir is a 64 KiB tmpfs: when it fills, recording stops with an ERROR
    STATUSTEXT and SYS_STATUS LOGGING unhealthy, while the commands, heartbeats and SIGINT go on
    (every tick used to fail: zero command; and SIGINT hung in close)."""
    import pytest
    from pymavlink.dialects.v20 import common as mav

    disk = tmp_path / "disk"
    if not _mount_small_tmpfs(disk, "64k"):
        pytest.skip("mounting a tmpfs is not permitted here (needs root / CAP_SYS_ADMIN)")
    zport, gcs, logs, lead, foll = _follower_logging_to(tmp_path, disk)
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = []
    try:
        aps = [start_autopilot(lead), start_autopilot(foll)]

        recv = functools.partial(_recv_from_follower, gcs)

        said = recv(lambda m: m.get_type() == "STATUSTEXT" and m.text.startswith("recording stopped"), 30)
        assert said is not None and said.severity == mav.MAV_SEVERITY_ERROR
        full_ns = time.time_ns()
        hb = [recv(lambda m: m.get_type() == "HEARTBEAT", 2.0) for _ in range(3)]
        assert all(h is not None and h.system_status == mav.MAV_STATE_ACTIVE for h in hb), "flying, armed"
        st = recv(lambda m: m.get_type() == "SYS_STATUS", 3.0)
        assert st is not None and not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_LOGGING
        assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_GPS, "the rest is healthy"
        t0 = time.monotonic()
        rc, err = stop(aps[1], signal.SIGINT, timeout_s=10)
        assert rc == 0 and time.monotonic() - t0 < 5, err[-2000:]
        assert "failed; commanding zero" not in err, "no tick failed"
    finally:
        for p in [*aps, plant]:
            try:
                stop(p, signal.SIGINT)
            except subprocess.TimeoutExpired:
                pass  # (stop() killed it) the tmpfs must be unmounted whatever happened
        gcs.close()
        subprocess.run(["umount", str(disk)], check=False)
    from autopilot.msgs import ActuatorCommand
    from gcs_tools.mcap_files import McapLog

    applied = [(m.log_time, ActuatorCommand.FromString(m.data).mode)
               for _, _, m in McapLog(logs / "plant.mcap").messages({"usv/2/cmd_applied"})]
    after = [mode for t, mode in applied if full_ns < t < full_ns + 2_000_000_000]
    assert len(after) > 100 and CommandMode.COMMAND_MODE_STOP not in after, "commands went on after the disk filled"


class GcsWatch(threading.Thread):
    """A GCS on a udpin port: every HEARTBEAT state, STATUSTEXT and GLOBAL_POSITION_INT, by sysid,
    with the wall time it arrived."""

    def __init__(self, port: int) -> None:
        super().__init__(daemon=True)
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, dialect="common")
        self.seen: list[tuple[float, int, str, object]] = []  # (wall s, sysid, type, value)
        self.halt = threading.Event()

    def run(self) -> None:
        while not self.halt.is_set():
            m = self.conn.recv_match(type=["HEARTBEAT", "STATUSTEXT", "GLOBAL_POSITION_INT"], blocking=True, timeout=0.2)
            if m is None:
                continue
            value = {"HEARTBEAT": lambda: m.system_status, "STATUSTEXT": lambda: m.text,
                     "GLOBAL_POSITION_INT": lambda: m.lat}[m.get_type()]()
            self.seen.append((time.monotonic(), m.get_srcSystem(), m.get_type(), value))

    def since(self, t0: float, sysid: int, kind: str) -> list:
        return [(t, v) for t, s, k, v in list(self.seen) if t >= t0 and s == sysid and k == kind]


def test_plant_death_is_told_to_the_gcs_and_a_virtual_leader_stops_broadcasting_a_frozen_position(tmp_path):
    """kill -9 the real-time plant: within a second both vessels say so (STATUSTEXT CRITICAL,
    HEARTBEAT CRITICAL) and the virtual leader's GLOBAL_POSITION_INT stops; a new plant on the
    same port: both say their own state is back and the position flows again."""
    from pymavlink.dialects.v20 import common as mav

    gcs_port = free_port()
    zport, peer, logs, lead, foll = leader_and_follower(tmp_path, "realtime", gcs_port)
    gcs = GcsWatch(gcs_port)
    gcs.start()
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = [start_autopilot(lead), start_autopilot(foll)]
    try:
        _wait_for(lambda: len(gcs.since(0, 1, "GLOBAL_POSITION_INT")) > 20, 30, "the leader's position")
        time.sleep(2.0)
        killed = time.monotonic()
        os.kill(plant.pid, signal.SIGKILL)
        plant.wait(10)
        time.sleep(3.0)
        for sid in (1, 2):
            texts = gcs.since(killed, sid, "STATUSTEXT")
            lost = [t for t, text in texts if "lost" in text and ("plant" in text or "own state" in text)]
            assert lost and lost[0] - killed < 1.0, (sid, texts)
            beats = gcs.since(killed + 1.0, sid, "HEARTBEAT")
            assert beats and all(v == mav.MAV_STATE_CRITICAL for _, v in beats), (sid, beats)
        frozen = gcs.since(killed + 0.5, 1, "GLOBAL_POSITION_INT")
        assert not frozen, f"{len(frozen)} frozen positions broadcast as live after the plant died"
        back = time.monotonic()
        plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant2.mcap"))
        _wait_for(lambda: len(gcs.since(back, 1, "GLOBAL_POSITION_INT")) > 10, 30, "the position again")
        for sid in (1, 2):  # the follower also leaves its leader-lost failsafe once the leader flows again
            _wait_for(lambda: any("back" in text for _, text in gcs.since(back, sid, "STATUSTEXT")), 10, f"{sid} back")
            _wait_for(lambda: gcs.since(back, sid, "HEARTBEAT")[-1][1] == mav.MAV_STATE_ACTIVE, 15, f"{sid} active")
    finally:
        gcs.halt.set()
        rcs = [stop(a, signal.SIGINT)[0] for a in aps]
        stop(plant, signal.SIGINT)
    assert rcs == [0, 0]


def test_a_payload_of_another_type_on_the_state_key_is_never_taken_as_own_state(tmp_path):
    """Issue 13: a well-formed VesselState 5 km away, published on usv/2/state without the typed
    envelope or typed as an ActuatorCommand, is rejected as wrong_type; the follower's recorded own
    state stays the plant's, and it keeps its slot."""
    from autopilot.msgs import SCHEMA_VERSION, VesselState
    from autopilot.zenoh_link import payload_encoding
    from gcs_tools.mcap_files import McapLog
    from plantproc import zenoh_session

    zport, peer, logs, lead, foll = leader_and_follower(tmp_path)
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    aps = [start_autopilot(lead), start_autopilot(foll)]
    forged = VesselState(schema_version=SCHEMA_VERSION, vessel_id=2, stamp_ns=1, seq=1, tick=1, x_n_m=5000.0,
                         y_e_m=5000.0, psi_rad=0.0, u_ms=0.0).SerializeToString()
    s = zenoh_session(zport)
    sent = 0
    try:
        pubs = [s.declare_publisher("usv/2/state"),
                s.declare_publisher("usv/2/state", encoding=payload_encoding("ActuatorCommand"))]
        _wait_for(lambda: (logs / "autopilot-2.mcap").exists(), 30, "the follower logs")
        end = time.monotonic() + 12.0
        while time.monotonic() < end:
            for p in pubs:
                p.put(forged)
                sent += 1
            time.sleep(0.01)
    finally:
        s.close()
        rcs = [stop(a, signal.SIGINT)[0] for a in aps]
        stop(plant, signal.SIGINT)
    assert rcs == [0, 0]
    from autopilot.msgs import VesselState as VS

    lg = McapLog(logs / "autopilot-2.mcap")
    xs = [VS.FromString(m.data).x_n_m for _, _, m in lg.messages({"usv/2/state_in"})]
    assert len(xs) > 300 and max(abs(x) for x in xs) < 1000.0, "every own state used came from the plant"
    counters = lg.metadata["counters"]
    assert int(counters["rejected_wrong_type"]) >= 0.9 * sent, (counters, sent)


SETTLE_S = 18.0  # wall s from the follower's start to its slot held (paper-line, real time: ~16 s measured)


def _mount_ext4_image(image, path, size_mb: int = 16) -> str | None:
    """An ext4 file system in ``image`` (a loop device) mounted on ``path`` with errors=remount-ro;
    returns its /sys/fs/ext4/<dev> directory, None where losetup / mkfs.ext4 / mount is not
    permitted. Writing its ``trigger_fs_error`` turns the mounted disk read-only under open files,
    as the kernel does to a real disk that fails: a plain ``mount -o remount,ro`` refuses (EBUSY)
    while the recorder holds its MCAP open for writing, so that cannot be the test's fault."""
    path.mkdir()
    with open(image, "wb") as f:
        f.truncate(size_mb << 20)
    steps = [["mkfs.ext4", "-q", "-F", str(image)], ["mount", "-o", "loop,errors=remount-ro", str(image), str(path)]]
    for cmd in steps:
        try:
            if subprocess.run(cmd, capture_output=True, text=True, timeout=30).returncode != 0:
                return None
        except (OSError, subprocess.TimeoutExpired):
            return None
    dev = subprocess.run(["findmnt", "-n", "-o", "SOURCE", str(path)], capture_output=True, text=True).stdout.strip()
    sysfs = f"/sys/fs/ext4/{os.path.basename(dev)}"
    if not os.path.exists(f"{sysfs}/trigger_fs_error"):
        subprocess.run(["umount", str(path)], check=False)
        return None
    return sysfs


class StatusWatch:
    """The follower's ControllerStatus as published on zenoh (each tick, recorded or not):
    (wall ns, dist_m, failsafe)."""

    def __init__(self, zport: int, sysid: int = 2) -> None:
        from autopilot.msgs import ControllerStatus
        from plantproc import zenoh_session

        self.seen: list[tuple[int, float, bool]] = []

        def on(sample) -> None:
            st = ControllerStatus.FromString(sample.payload.to_bytes())
            self.seen.append((time.time_ns(), st.dist_m, st.failsafe))

        self.session = zenoh_session(zport)
        self.sub = self.session.declare_subscriber(f"usv/{sysid}/status", on)

    def between(self, t0_ns: float, t1_ns: float) -> list[tuple[int, float, bool]]:
        return [x for x in list(self.seen) if t0_ns <= x[0] <= t1_ns]

    def close(self) -> None:
        self.session.close()


def test_a_log_disk_that_turns_read_only_degrades_the_log_not_control(tmp_path):
    """The follower's log disk (ext4 on a loop device) goes read-only under the running process,
    as a failing disk does: recording stops with an ERROR STATUSTEXT and SYS_STATUS LOGGING
    unhealthy, the commands go on and the follower keeps its slot (judged from the plant's log),
    SIGINT stops it at once, and the MCAP written before is readable up to <= 1 s before it."""
    import pytest
    from pymavlink.dialects.v20 import common as mav

    from autopilot.msgs import ActuatorCommand
    from gcs_tools.mcap_files import McapLog

    disk = tmp_path / "disk"
    sysfs = _mount_ext4_image(tmp_path / "disk.img", disk)
    if sysfs is None:
        pytest.skip("a loop-device ext4 with trigger_fs_error is not permitted here (needs root, losetup, mkfs.ext4)")
    zport, gcs, logs, lead, foll = _follower_logging_to(tmp_path, disk)
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    status = StatusWatch(zport)
    aps = []

    recv = functools.partial(_recv_from_follower, gcs)

    try:
        aps = [start_autopilot(lead), start_autopilot(foll)]
        st = recv(lambda m: m.get_type() == "SYS_STATUS", 10.0)
        assert st is not None and st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_LOGGING, "logging at first"
        # converged in the slot (the plant's log: within ~5 mm over the last 2 s); the GCS socket
        # read meanwhile, or its full buffer drops the STATUSTEXT the test waits for
        recv(lambda m: False, SETTLE_S)
        ro_ns = time.time_ns()
        with open(f"{sysfs}/trigger_fs_error", "w") as f:
            f.write("test: the log disk fails\n")  # errors=remount-ro: read-only from here on
        said = recv(lambda m: m.get_type() == "STATUSTEXT" and m.text.startswith("recording stopped"), 5.0)
        assert said is not None and said.severity == mav.MAV_SEVERITY_ERROR, "the GCS is told"
        said_s = (time.time_ns() - ro_ns) * 1e-9
        hb = [recv(lambda m: m.get_type() == "HEARTBEAT", 2.0) for _ in range(3)]
        assert all(h is not None and h.system_status == mav.MAV_STATE_ACTIVE for h in hb), "flying, armed"
        st = recv(lambda m: m.get_type() == "SYS_STATUS", 3.0)
        assert st is not None and not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_LOGGING
        assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_GPS, "the rest is healthy"
        time.sleep(6.0)  # control without a log
        assert aps[1].poll() is None
        t0 = time.monotonic()
        rc, err = stop(aps[1], signal.SIGINT, timeout_s=10)
        assert rc == 0 and time.monotonic() - t0 < 5, err[-2000:]
        assert "Traceback" not in err and "failed; commanding zero" not in err, err[-2000:]
        end_ns = time.time_ns()
        ticks, lg = _status_ticks(disk / "autopilot-2.mcap")  # read through the mount, read-only now
    finally:
        for p in [*aps, plant]:
            try:
                stop(p, signal.SIGINT)
            except subprocess.TimeoutExpired:
                pass  # (stop() killed it) the disk must be unmounted whatever happened
        gcs.close()
        status.close()
        subprocess.run(["umount", str(disk)], check=False)
    lost_s = (ro_ns - ticks[-1]) * 1e-9
    # what reached the disk itself (not the page cache): unmounted, the image mounted again
    # (its journal replayed); a disk that fails keeps what was synced before, at most ~1 s old
    assert subprocess.run(["mount", "-o", "loop", str(tmp_path / "disk.img"), str(disk)]).returncode == 0
    try:
        synced = _status_ticks(disk / "autopilot-2.mcap")[0] if (disk / "autopilot-2.mcap").stat().st_size else []
    finally:
        subprocess.run(["umount", str(disk)], check=False)
    on_disk_lost_s = (ro_ns - synced[-1]) * 1e-9 if synced else math.inf
    assert on_disk_lost_s < 1.0, f"{on_disk_lost_s:.3f} s of log lost on the disk itself ({len(synced)} ticks kept)"
    assert len(ticks) > 200 and not lg.complete and lost_s < 1.0, f"{lost_s:.3f} s of log lost (<= 1 s)"
    # the follower's loop went on (its status on zenoh, each tick), in its slot (as the
    # reliability suite judges it: |e| < 0.1 m), never in failsafe
    before = status.between(ro_ns - 2e9, ro_ns)
    after = status.between(ro_ns, end_ns - 0.5e9)
    span_s = (end_ns - 0.5e9 - ro_ns) * 1e-9
    err = max(abs(d - 5.0) for _, d, _ in after)
    assert len(before) > 50 and len(after) > 0.5 * 50.0 * span_s, f"the loop went on: {len(after)} in {span_s:.1f} s"
    assert not any(f for *_, f in after), "no failsafe"
    # and the plant got the commands: a loop that stopped leaves every applied command stale (the
    # bound leaves room for a machine so loaded that the plant and the follower both starve)
    applied = [(t, c) for t, c in ((m.log_time, ActuatorCommand.FromString(m.data))
                                    for _, _, m in McapLog(logs / "plant.mcap").messages({"usv/2/cmd_applied"}))
               if ro_ns < t < end_ns - 200_000_000]
    assert len(applied) > 100, len(applied)
    assert all(math.isfinite(c.tau_u_n) and math.isfinite(c.tau_r_nm) for _, c in applied)
    stopped = sum(c.mode == CommandMode.COMMAND_MODE_STOP for _, c in applied)
    assert stopped <= 0.25 * len(applied), f"commands went on after the disk went read-only ({stopped} stale)"
    assert err < 0.1, f"kept its slot after the disk went read-only: |e| {err:.3f} m"
    print(f"told in {said_s:.2f} s; {lost_s:.3f} s of log lost ({on_disk_lost_s:.3f} s on disk); "
          f"|e| <= {err:.3f} m after; {stopped} of {len(applied)} applied "
          f"stale")


def test_a_read_only_log_dir_at_start_is_one_line_and_an_exit(tmp_path):
    """The log dir on a file system mounted read-only: exit 1 with one line naming it, no
    traceback, promptly (nothing is left running: no zenoh session, no socket)."""
    import pytest

    disk = tmp_path / "ro"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(disk)],
                      capture_output=True).returncode != 0:
        pytest.skip("mounting a tmpfs is not permitted here (needs root / CAP_SYS_ADMIN)")
    try:
        for log_dir in (disk, disk / "logs"):  # the dir itself, and one to create on it
            cfg = write_vessel_config(tmp_path / "v.toml", 7, "follower", [f"udpout:127.0.0.1:{free_port()}"],
                                      free_port(), "realtime", log_dir, {})
            cfg.write_text(cfg.read_text().replace(f"{log_dir}/params-7.json", f"{tmp_path}/params-7.json"))
            t0 = time.monotonic()
            p = subprocess.run([cli("usv-autopilot"), "--config", str(cfg)], capture_output=True, text=True, timeout=30)
            lines = [x for x in p.stderr.splitlines() if " INFO " not in x]
            assert p.returncode == 1 and len(lines) == 1 and "cannot start" in lines[0], (log_dir, p.stderr[-2000:])
            assert "Read-only file system" in lines[0] and "Traceback" not in p.stderr, lines
            assert time.monotonic() - t0 < 15
    finally:
        subprocess.run(["umount", str(disk)], check=False)
