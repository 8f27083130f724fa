"""Vehicle semantics of issue 11 against real processes (real zenoh, real MAVLink over UDP, MCAP
read back): HOLD holds where it is entered, every time."""

import math
import signal
import threading
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from plantproc import free_port, start_plant, stop
from swarmproc import start_autopilot, write_vessel_config

CP_OFFSET_M = 10.0  # the practical preset's control point


def _mode_script(port: int, sysid: int, schedule: list[tuple[float, int]], done: threading.Event, sent: list):
    """A pymavlink GCS: at each sim time of the schedule (read from the vessel's own
    GLOBAL_POSITION_INT.time_boot_ms, sim time in lockstep) send DO_SET_MODE."""
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190,
                                     dialect="common")
    addr, todo = None, list(schedule)
    try:
        while todo and not done.is_set():
            m = gcs.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.2)
            if m is None or m.get_srcSystem() != sysid:
                continue
            addr = gcs.last_address
            t_s = m.time_boot_ms * 1e-3
            if t_s >= todo[0][0]:
                gcs.last_address = addr
                gcs.mav.command_long_send(sysid, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, todo[0][1], 0, 0, 0, 0, 0)
                sent.append((t_s, todo.pop(0)[1]))
    finally:
        gcs.close()


def _episodes(path, vid: int):
    """[(sim time s, target (x, y), control point (x, y))] at the first tick of every HOLD episode,
    and every HOLD tick's target by episode, from the follower's MCAP."""
    from mcap.reader import make_reader

    from autopilot.msgs import ActuatorCommand, CommandMode, VesselState

    cmd, tgt, own = {}, {}, {}
    with open(path, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages():
            if ch.topic == f"usv/{vid}/cmd":
                c = ActuatorCommand.FromString(m.data)
                cmd[c.state_tick] = c.mode
            elif ch.topic == f"usv/{vid}/target":
                s = VesselState.FromString(m.data)
                tgt[s.tick] = (s.x_n_m, s.y_e_m)
            elif ch.topic == f"usv/{vid}/state_in":
                s = VesselState.FromString(m.data)
                own[s.tick] = s
    out, targets, prev = [], [], None
    for k in sorted(cmd):
        hold = cmd[k] == CommandMode.COMMAND_MODE_HOLD and k in tgt and k in own
        if hold and prev is not True:
            s = own[k]
            cp = (s.x_n_m + CP_OFFSET_M * math.cos(s.psi_rad), s.y_e_m + CP_OFFSET_M * math.sin(s.psi_rad))
            out.append((s.stamp_ns * 1e-9, tgt[k], cp))
            targets.append(set())
        if hold:
            targets[-1].add(tgt[k])
        prev = hold
    return out, targets


def test_hold_twice_minutes_apart_holds_where_it_is_entered(tmp_path):
    """Issue 11 item 1: enter HOLD, resume, drive on for two minutes of sim time, enter HOLD
    again: each time the target is the control point at entry (within 1 m), never the first
    hold point (which the old code drove back to, 100-450 m behind)."""
    zport, gport, peer = free_port(), free_port(), free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    lead = write_vessel_config(tmp_path / "v1.toml", 1, "virtual-leader", [f"udpout:127.0.0.1:{peer}"], zport,
                               "lockstep", logs, {})
    foll = write_vessel_config(tmp_path / "v2.toml", 2, "follower", [f"udpout:127.0.0.1:{gport}",
                                                                     f"udpin:127.0.0.1:{peer}"], zport, "lockstep",
                               logs, {"FORM_DIST_M": 5.0, "FORM_ANG_DEG": 90.0})
    schedule = [(30.0, 4), (40.0, 6), (160.0, 4), (170.0, 6)]  # HOLD, FOLLOW, two minutes on, HOLD, FOLLOW
    done, sent = threading.Event(), []
    gcs = threading.Thread(target=_mode_script, args=(gport, 2, schedule, done, sent), daemon=True)
    gcs.start()
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "190",
                        "--wait-autopilots", "1", ready=False)
    aps = [start_autopilot(lead), start_autopilot(foll)]
    t0 = time.monotonic()
    try:
        _, err = plant.communicate(timeout=400)
    finally:
        done.set()
        rcs = [stop(a, signal.SIGTERM)[0] for a in aps]
    print(f"190 s of sim time in {time.monotonic() - t0:.0f} s wall; modes sent at {sent}")
    assert plant.returncode == 0 and rcs == [0, 0], err[-2000:]
    assert [m for _, m in sent] == [4, 6, 4, 6], sent
    eps, targets = _episodes(logs / "autopilot-2.mcap", 2)
    assert len(eps) == 2, eps
    (t1, tgt1, cp1), (t2, tgt2, cp2) = eps
    assert t2 - t1 >= 100.0, (t1, t2)  # minutes apart in sim time
    assert math.dist(cp1, cp2) > 100.0, (cp1, cp2)  # the boat went on: the old hold point is far behind
    for tgt, cp in ((tgt1, cp1), (tgt2, cp2)):
        assert math.dist(tgt, cp) < 1.0, (tgt, cp)  # the target is where the control point was at entry
    assert all(len(t) == 1 for t in targets), "one fixed target per hold"


def test_real_time_swarm_start_sends_no_leader_lost(tmp_path):
    """Issue 11 item 5: a GCS listening from before a real-time swarm starts sees each follower
    wait (INFO), hear its leader and arm, and never a CRITICAL "leader lost" / CRITICAL heartbeat."""
    import os
    import subprocess

    from conftest import ROOT

    gport = free_port()
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gport}", source_system=255, source_component=190,
                                     dialect="common")
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(tmp_path / "run"),
                           "--gcs-port", str(gport), "--zenoh-port", str(free_port()), "--peer-base-port",
                           str(26000 + (os.getpid() % 500) * 40), "--duration", "15"], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True, start_new_session=True)
    texts, critical_hb, armed = [], set(), set()
    try:
        end = time.monotonic() + 60
        while time.monotonic() < end and sw.poll() is None:
            m = gcs.recv_match(type=["STATUSTEXT", "HEARTBEAT"], blocking=True, timeout=0.2)
            if m is None or m.get_srcSystem() not in (2, 3):
                continue
            if m.get_type() == "STATUSTEXT":
                texts.append((m.get_srcSystem(), m.severity, m.text))
            else:
                if m.system_status == mav.MAV_STATE_CRITICAL:
                    critical_hb.add(m.get_srcSystem())
                if m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED:
                    armed.add(m.get_srcSystem())
        out, err = sw.communicate(timeout=60)
    finally:
        if sw.poll() is None:
            os.killpg(sw.pid, signal.SIGINT)
            sw.communicate(timeout=60)
        gcs.close()
    assert sw.returncode == 0, err[-2000:]
    for vid in (2, 3):
        mine = [(sev, t) for v, sev, t in texts if v == vid]
        assert any("leader heard" in t for _, t in mine), mine
        assert not any("leader lost" in t or sev <= mav.MAV_SEVERITY_CRITICAL for sev, t in mine), mine
    assert armed == {2, 3} and not critical_hb, (armed, critical_hb)
