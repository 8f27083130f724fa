"""usv-autopilot as real processes: against the real plant in lockstep, and a real MAVLink client."""

import math
import signal

import numpy as np
import subprocess
import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from autopilot.leader_input import LOCKSTEP_WAIT_S
from autopilot.param_store import ALL_PARAMS
from conftest import cli
from plantproc import _wait_line, free_port, start_plant, stop
from sitl_plant.metrics import run_metrics
from sitl_plant.scenario import resolve
from sitl_plant.study.simulator import simulate
from swarmproc import follower_log_metrics, line_formation, start_autopilot, start_autopilots, write_vessel_config


def test_lockstep_formation_matches_in_process_simulator(tmp_path):
    zport, cfgs, logs = line_formation(tmp_path)
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "80",
                        "--mcap", str(logs / "plant.mcap"), "--wait-autopilots", "2", ready=False)
    aps = start_autopilots(cfgs[v] for v in (1, 2, 3))
    try:
        _, err = plant.communicate(timeout=180)
    finally:
        rcs = [stop(a, signal.SIGTERM)[0] for a in aps]
    assert plant.returncode == 0, err[-2000:]
    assert "lockstep timeouts 0" in err
    assert rcs == [0, 0, 0]
    scn = resolve("paper-line", "practical")
    ref = run_metrics(simulate(scn), scn, "practical")["vessels"]
    for vid, ang in ((2, math.pi / 2), (3, -math.pi / 2)):
        got, _ = follower_log_metrics(logs / f"autopilot-{vid}.mcap", vid, 5.0, ang)
        r = ref[str(vid)]
        for key in ("peak_u", "settle_distance_s", "settle_angle_s", "peak_tau_u", "tv_tau_u", "tv_tau_r"):
            assert got[key] == pytest.approx(r[key], rel=0.05), (vid, key, got[key], r[key])
        assert got["rms_distance_m"] < 0.01 and abs(got["rms_distance_m"] - r["rms_distance_m"]) < 0.005, (vid, got, r)


def test_leader_lost_failsafe_then_resume(tmp_path):
    zport, cfgs, logs = line_formation(tmp_path)
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "180",
                        "--wait-autopilots", "2", ready=False)
    leader = start_autopilot(cfgs[1])
    followers = [start_autopilot(cfgs[v]) for v in (2, 3)]
    try:
        for f in followers:  # the leader must have been heard, or its loss is only "waiting"
            _wait_line(f, "leader heard", 60, stream="stderr")
        stop(leader, signal.SIGKILL)
        # a lockstep follower waits LOCKSTEP_WAIT_S (wall) for a silent leader, then the sim moves
        # on without it; the leader comes back once both followers declared it lost (FS_LEAD_TMO_S
        # of sim time later), not after a fixed wall time (lockstep runs many times real time)
        for f in followers:
            _wait_line(f, "leader lost", LOCKSTEP_WAIT_S + 60, stream="stderr")
        leader = start_autopilot(cfgs[1])
        _, err = plant.communicate(timeout=180)
    finally:
        stop(leader, signal.SIGTERM)
        out = [stop(f, signal.SIGTERM) for f in followers]
    assert plant.returncode == 0
    for (rc, ferr), vid in zip(out, (2, 3)):
        assert rc == 0
        assert "leader back" in ferr  # "leader lost" was read above
        m, s = follower_log_metrics(logs / f"autopilot-{vid}.mcap", vid, 5.0, math.pi / 2 if vid == 2 else -math.pi / 2)
        from autopilot.msgs import CommandMode

        hold = s["mode"] == CommandMode.COMMAND_MODE_HOLD
        assert hold.any(), "entered the configured failsafe (HOLD)"
        first = int(hold.argmax())
        assert s["leader_age_s"][first] <= 1.0 + 0.03, "within FS_LEAD_TMO_S of the last leader fix"
        assert s["mode"][-1] == CommandMode.COMMAND_MODE_FORMATION, "resumed"
        assert abs(s["dist"][-1] - 5.0) < 0.5, "back in its slot"
        _failsafe_in_the_foxglove_log(logs / f"autopilot-{vid}.mcap", vid, s["t"][first])


def _failsafe_in_the_foxglove_log(path, vid: int, hold_t_s: float) -> None:
    """The failsafe and its end as foxglove.Log entries (read as Foxglove does), stamped with the
    sim time of the tick that entered it."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    with open(path, "rb") as fh:
        logs = [(d.timestamp.seconds + d.timestamp.nanos * 1e-9, d.level, d.message) for _, ch, _, d in
                make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=[f"usv/{vid}/log"])]
    lost = [(t, lvl) for t, lvl, text in logs if text == "FAILSAFE leader lost: HOLD"]
    back = [t for t, lvl, text in logs if text == "leader back: formation resumed" and lvl == 2]  # INFO
    assert len(lost) == 1 and lost[0][1] == 5, logs  # FATAL: MAV_SEVERITY_CRITICAL
    assert abs(lost[0][0] - hold_t_s) < 1e-6, (lost, hold_t_s)
    assert len(back) == 1 and back[0] > lost[0][0], logs


def test_follower_waits_for_its_leader_without_a_failsafe_alarm(tmp_path):
    """A follower that has never heard its leader is waiting, not in failsafe: an INFO
    "waiting for leader", no CRITICAL "leader lost", HEARTBEAT not CRITICAL, zero command."""
    zport, gcs_port = free_port(), free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    cfg = write_vessel_config(tmp_path / "v2.toml", 2, "follower", [f"udpout:127.0.0.1:{gcs_port}"], zport,
                              "realtime", logs, {"FORM_DIST_M": 5.0})
    gcs = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=255, source_component=190,
                                     dialect="common")
    plant = start_plant(zport, "--scenario", "paper-line", "--mcap", str(logs / "plant.mcap"))
    ap = start_autopilot(cfg)
    texts, states = [], []
    try:
        end = time.monotonic() + 4.0
        while time.monotonic() < end:
            m = gcs.recv_match(type=["STATUSTEXT", "HEARTBEAT"], blocking=True, timeout=0.2)
            if m is None or m.get_srcSystem() != 2:
                continue
            if m.get_type() == "STATUSTEXT":
                texts.append((m.severity, m.text))
            else:
                states.append(m.system_status)
    finally:
        rc, err = stop(ap, signal.SIGTERM)
        stop(plant, signal.SIGTERM)
    assert rc == 0, err[-2000:]
    assert any("waiting for leader" in t and sev == mav.MAV_SEVERITY_INFO for sev, t in texts), texts
    assert not any("leader lost" in t for _, t in texts), texts
    assert len(states) >= 3 and mav.MAV_STATE_CRITICAL not in states, states
    from mcap.reader import make_reader

    from autopilot.msgs import ActuatorCommand, CommandMode

    with open(logs / "autopilot-2.mcap", "rb") as f:
        cmds = [ActuatorCommand.FromString(m.data) for _, _, m in make_reader(f).iter_messages(topics=["usv/2/cmd"])]
    assert len(cmds) > 100, "the loop ran"
    modes = {c.mode for c in cmds}  # HOLD only before the first own state (nothing to hold yet)
    assert CommandMode.COMMAND_MODE_STOP in modes and modes <= {CommandMode.COMMAND_MODE_STOP,
                                                                CommandMode.COMMAND_MODE_HOLD}, modes
    assert all(c.tau_u_n == 0.0 and c.tau_r_nm == 0.0 for c in cmds)


# --- MAVLink client ---------------------------------------------------------------------
def _gcs(port):
    c = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common")
    return c


def _recv(c, types, timeout=5.0, cond=lambda m: True):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = c.recv_match(type=types, blocking=True, timeout=0.2)
        if m is not None and m.get_srcSystem() == 7 and cond(m):
            return m
    return None


def _start_single(tmp_path, gcs_port, extra=()):
    logs = tmp_path / "logs"
    logs.mkdir(exist_ok=True)
    cfg = write_vessel_config(tmp_path / "v7.toml", 7, "follower", [f"udpout:127.0.0.1:{gcs_port}"], free_port(),
                              "realtime", logs, {"FORM_DIST_M": 5.0})
    return start_autopilot(cfg)


def test_real_mavlink_client_params_commands_modes(tmp_path):
    port = free_port()
    gcs = _gcs(port)
    ap = _start_single(tmp_path, port)
    try:
        hb = _recv(gcs, "HEARTBEAT")
        assert hb is not None, "heartbeat seen"
        assert (hb.type, hb.autopilot, hb.custom_mode) == (mav.MAV_TYPE_SURFACE_BOAT, mav.MAV_AUTOPILOT_ARDUPILOTMEGA, 6)
        assert not hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED, "arm_on_start, but no own state: still disarmed"
        # full parameter list
        gcs.mav.param_request_list_send(7, 1)
        seen = {}
        end = time.monotonic() + 10
        while len(seen) < len(ALL_PARAMS) and time.monotonic() < end:
            m = _recv(gcs, "PARAM_VALUE", 1.0)
            if m is not None:
                seen[m.param_index] = m
        assert len(seen) == len(ALL_PARAMS) and all(m.param_count == len(ALL_PARAMS) for m in seen.values())
        names = {m.param_id for m in seen.values()}
        assert {"FORM_DIST_M", "FOLL_SYSID", "K1", "TAU_U_MAX_N", "FS_LEAD_ACT"} <= names
        # PARAM_SET echoed with the new value
        gcs.mav.param_set_send(7, 1, b"FORM_DIST_M", 7.5, mav.MAV_PARAM_TYPE_REAL32)
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FORM_DIST_M")
        assert m is not None and m.param_value == 7.5
        gcs.mav.param_set_send(7, 1, b"FOLL_SYSID", 4.0, mav.MAV_PARAM_TYPE_INT32)  # C_CAST integer
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FOLL_SYSID")
        assert m is not None and m.param_value == 4.0 and m.param_type == mav.MAV_PARAM_TYPE_INT32
        import struct

        as_bytes = struct.unpack("<f", struct.pack("<i", 2))[0]  # BYTEWISE integer 2 (MAVSDK style)
        gcs.mav.param_set_send(7, 1, b"FS_LEAD_ACT", as_bytes, mav.MAV_PARAM_TYPE_INT32)
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FS_LEAD_ACT")
        assert m is not None and struct.unpack("<i", struct.pack("<f", m.param_value))[0] == 2, "echoed bytewise"
        # bad values refused: the old value echoed, STATUSTEXT says why
        for bad in (math.nan, -3.0):
            gcs.mav.param_set_send(7, 1, b"FORM_DIST_M", bad, mav.MAV_PARAM_TYPE_REAL32)
            echo, why = None, None
            end = time.monotonic() + 5
            while (echo is None or why is None) and time.monotonic() < end:
                m = _recv(gcs, ["PARAM_VALUE", "STATUSTEXT"], 0.5)
                if m is None:
                    continue
                if m.get_type() == "PARAM_VALUE" and m.param_id == "FORM_DIST_M":
                    echo = m
                elif m.get_type() == "STATUSTEXT" and "refused" in m.text:
                    why = m
            assert echo is not None and echo.param_value == 7.5, "old value echoed"
            assert why is not None and "FORM_DIST_M" in why.text, "STATUSTEXT says why"
        # addressed to another vehicle: ignored
        gcs.mav.param_request_read_send(99, 1, b"FORM_DIST_M", -1)
        assert _recv(gcs, "PARAM_VALUE", 1.0, cond=lambda m: m.param_id == "FORM_DIST_M") is None
        # unknown command: exactly one UNSUPPORTED
        gcs.mav.command_long_send(7, 1, mav.MAV_CMD_DO_SET_SERVO, 0, 1, 1500, 0, 0, 0, 0, 0)
        ack = _recv(gcs, "COMMAND_ACK", cond=lambda m: m.command == mav.MAV_CMD_DO_SET_SERVO)
        assert ack is not None and ack.result == mav.MAV_RESULT_UNSUPPORTED
        assert _recv(gcs, "COMMAND_ACK", 1.0, cond=lambda m: m.command == mav.MAV_CMD_DO_SET_SERVO) is None
        # mode change visible in the next heartbeat; COMMAND_INT works too
        gcs.mav.command_int_send(7, 1, 0, mav.MAV_CMD_DO_SET_MODE, 0, 0, 1, 4, 0, 0, 0, 0, 0)
        ack = _recv(gcs, "COMMAND_ACK", cond=lambda m: m.command == mav.MAV_CMD_DO_SET_MODE)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
        assert _recv(gcs, "HEARTBEAT", 3.0, cond=lambda m: m.custom_mode == 4) is not None
        # stream rate set by SET_MESSAGE_INTERVAL (SYS_STATUS to 10 Hz), NaN in unused params is fine
        gcs.mav.command_long_send(7, 1, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0, mav.MAVLINK_MSG_ID_SYS_STATUS, 100000,
                                  math.nan, math.nan, math.nan, math.nan, 0)
        ack = _recv(gcs, "COMMAND_ACK", cond=lambda m: m.command == mav.MAV_CMD_SET_MESSAGE_INTERVAL)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
        n, t_end = 0, time.monotonic() + 2.0
        while time.monotonic() < t_end:
            if _recv(gcs, "SYS_STATUS", 0.3) is not None:
                n += 1
        assert 14 <= n <= 26, n  # ~20 in 2 s (the default is 1 Hz)
        # arming refused by the pre-arm checks (no plant: no own state), with the reason; capabilities, missions
        gcs.mav.command_long_send(7, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        texts = []
        ack = _recv(gcs, ["COMMAND_ACK", "STATUSTEXT"], cond=lambda m: m.get_type() == "COMMAND_ACK" and m.command ==
                    mav.MAV_CMD_COMPONENT_ARM_DISARM or (m.get_type() == "STATUSTEXT" and texts.append(m.text)))
        assert ack is not None and ack.result == mav.MAV_RESULT_TEMPORARILY_REJECTED
        assert any(t.startswith("PreArm") and "own state" in t for t in texts), texts
        assert _recv(gcs, "HEARTBEAT", 3.0, cond=lambda m: not m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED) is not None
        gcs.mav.command_long_send(7, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        v = _recv(gcs, "AUTOPILOT_VERSION")
        assert v is not None and v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        assert v.capabilities & mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        gcs.mav.mission_request_list_send(7, 1)
        mc = _recv(gcs, "MISSION_COUNT")
        assert mc is not None and mc.count == 0
    finally:
        rc, err = stop(ap, signal.SIGINT)
    assert rc == 0, err[-2000:]
    # persisted across a restart
    ap = _start_single(tmp_path, port)
    try:
        assert _recv(gcs, "HEARTBEAT") is not None  # the GCS learns the new process's UDP address
        gcs.mav.param_request_read_send(7, 1, b"FORM_DIST_M", -1)
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FORM_DIST_M")
        assert m is not None and m.param_value == 7.5
        gcs.mav.param_request_read_send(7, 1, b"FOLL_SYSID", -1)
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FOLL_SYSID")
        assert m is not None and m.param_value == 4.0
    finally:
        stop(ap, signal.SIGINT)
        gcs.close()


def test_check_config_exit_codes(tmp_path):
    cfg = write_vessel_config(tmp_path / "v.toml", 2, "follower", ["udpout:127.0.0.1:14550"], 7447, "realtime",
                              tmp_path, {"FORM_DIST_M": 5.0})
    p = subprocess.run([cli("usv-autopilot"), "--config", str(cfg), "--check-config"], capture_output=True, text=True)
    assert p.returncode == 0 and "ok" in p.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text(cfg.read_text().replace("sysid = 2", "sysid = 300").replace('"realtime"', '"fast"')
                   .replace("FORM_DIST_M = 5.0", "FORM_DIST_M = -1.0"))
    p = subprocess.run([cli("usv-autopilot"), "--config", str(bad), "--check-config"], capture_output=True, text=True)
    assert p.returncode == 2
    for field in ("vehicle.sysid", "loop.pacing", "params.FORM_DIST_M"):
        assert field in p.stderr
    v = subprocess.run([cli("usv-autopilot"), "--version"], capture_output=True, text=True)
    assert v.returncode == 0 and "0.1.0" in v.stdout


def test_signing_refuses_unsigned_commands_but_telemetry_flows(tmp_path):
    port = free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    key = tmp_path / "key.txt"
    key.write_text("correct horse battery staple\n")
    cfg = write_vessel_config(tmp_path / "v7.toml", 7, "follower", [f"udpout:127.0.0.1:{port}"], free_port(),
                              "realtime", logs, {"FORM_DIST_M": 5.0})
    cfg.write_text(cfg.read_text().replace("[zenoh]", f'signing_key_file = "{key}"\n[zenoh]'))
    gcs = _gcs(port)
    ap = start_autopilot(cfg)
    try:
        assert _recv(gcs, "HEARTBEAT") is not None, "telemetry reaches an unsigned GCS"
        gcs.mav.param_set_send(7, 1, b"FORM_DIST_M", 6.0, mav.MAV_PARAM_TYPE_REAL32)
        gcs.mav.command_long_send(7, 1, mav.MAV_CMD_DO_SET_SERVO, 0, 1, 1500, 0, 0, 0, 0, 0)
        assert _recv(gcs, ["PARAM_VALUE", "COMMAND_ACK"], 2.0) is None, "unsigned PARAM_SET / COMMAND refused"
        import hashlib

        gcs.setup_signing(hashlib.sha256(b"correct horse battery staple").digest(), sign_outgoing=True)
        gcs.mav.param_set_send(7, 1, b"FORM_DIST_M", 6.0, mav.MAV_PARAM_TYPE_REAL32)
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FORM_DIST_M")
        assert m is not None and m.param_value == 6.0, "a signed PARAM_SET is accepted"
    finally:
        rc, err = stop(ap, signal.SIGINT)
        gcs.close()
    assert rc == 0
    assert "correct horse" not in err and "battery" not in err, "the key is never logged"
    from mcap.reader import make_reader

    with open(logs / "autopilot-7.mcap", "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert int(meta["counters"]["unsigned_refused"]) >= 2


def test_a_captured_signed_param_set_is_a_replay_on_every_endpoint_and_after_a_restart(tmp_path):
    """Issue 13: signing timestamps are one store for all of a vessel's endpoints, persisted
    beside its parameter file (signing_store.py)."""
    import hashlib
    import socket

    gport, peer = free_port(), free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    key = tmp_path / "key.txt"
    key.write_text("correct horse battery staple\n")
    cfg = write_vessel_config(tmp_path / "v7.toml", 7, "follower", [f"udpout:127.0.0.1:{gport}", f"udpin:127.0.0.1:{peer}"],
                              free_port(), "realtime", logs, {"FORM_DIST_M": 5.0})
    cfg.write_text(cfg.read_text().replace("[zenoh]", f'signing_key_file = "{key}"\n[zenoh]'))
    signer = mav.MAVLink(None, 255, 190)
    signer.signing.secret_key = hashlib.sha256(b"correct horse battery staple").digest()
    signer.signing.sign_outgoing, signer.signing.link_id = True, 1
    from autopilot.signing_store import now_timestamp

    signer.signing.timestamp = now_timestamp()

    def frame(value):
        return bytes(signer.param_set_encode(7, 1, b"FORM_DIST_M", value, mav.MAV_PARAM_TYPE_REAL32).pack(signer))

    def dist(gcs):  # an unsigned read (reads need no signature), after whatever echoes came before
        time.sleep(0.3)
        while gcs.recv_match(type="PARAM_VALUE", blocking=False) is not None:
            pass
        gcs.mav.param_request_read_send(7, 1, b"FORM_DIST_M", -1)
        m = _recv(gcs, "PARAM_VALUE", cond=lambda m: m.param_id == "FORM_DIST_M")
        return m.param_value if m else None

    captured_6, newer_8 = frame(6.0), frame(8.0)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs = _gcs(gport)
    ap = start_autopilot(cfg)
    try:
        assert _recv(gcs, "HEARTBEAT") is not None
        gcs.write(captured_6)
        assert dist(gcs) == 6.0, "the signed frame, first time: accepted"
        gcs.write(newer_8)
        assert dist(gcs) == 8.0
        raw.sendto(captured_6, ("127.0.0.1", peer))  # replayed to the vessel's other endpoint
        time.sleep(0.5)
        assert dist(gcs) == 8.0, "a replay on another endpoint is refused"
    finally:
        assert stop(ap, signal.SIGINT)[0] == 0
    assert (logs / "params-7.signing.json").exists()
    ap = start_autopilot(cfg)
    try:
        assert _recv(gcs, "HEARTBEAT") is not None
        assert dist(gcs) == 8.0
        gcs.write(captured_6)  # the same capture after a restart
        raw.sendto(newer_8, ("127.0.0.1", peer))
        time.sleep(0.5)
        assert dist(gcs) == 8.0, "after a restart the capture is still a replay"
        gcs.write(frame(9.0))
        assert dist(gcs) == 9.0, "a fresh signed frame still passes"
    finally:
        assert stop(ap, signal.SIGINT)[0] == 0
        gcs.close()
        raw.close()


def test_mavproxy_recognises_vessels_and_reads_their_parameters(tmp_path):
    """MAVProxy, headless, on one UDP port shared by two vehicles: both detected, all params read.

    Its console is read line by line on a thread (tests/mavproxyproc.py): a select() on the pipe
    beside a buffered readline() loses the lines already in the buffer (how this test once flaked).
    """
    from mavproxyproc import MavProxy

    port = free_port()
    logs = tmp_path / "logs"
    logs.mkdir()
    aps = []
    for sysid in (7, 8):
        cfg = write_vessel_config(tmp_path / f"v{sysid}.toml", sysid, "follower", [f"udpout:127.0.0.1:{port}"],
                                  free_port(), "realtime", logs, {"FORM_DIST_M": float(sysid)})
        aps.append(start_autopilot(cfg))
    out = tmp_path / "mavproxy"
    out.mkdir()
    mp = MavProxy(port, 7, out)
    try:
        assert mp.wait("Detected vehicle 7:1", 30), mp.text[-3000:]
        mark = mp.send("param fetch")
        saved = mp.wait(f"Saved {len(ALL_PARAMS)} parameters", 60, mark)  # a pass takes a few seconds
        both = mp.wait("Detected vehicle 8:1", 30)
    finally:
        text = mp.close()
        for a in aps:
            stop(a, signal.SIGINT)
    assert saved and both, text[-3000:]
    assert "Mode FOLLOW" in text or "FOLLOW>" in text, "MAVProxy shows the mode by name"
    assert "FTP: request timed out" not in text, "the FTP request is refused at once (mavlink_ftp.py)"
    parm = (out / "mav_7_1.parm").read_text().split("\n")
    values = dict(line.split()[:2] for line in parm if line.strip())
    assert float(values["FORM_DIST_M"]) == 7.0 and float(values["TAU_U_MAX_N"]) == 2e5


def test_leader_role_waypoints(tmp_path):
    """LEAD_PATH = waypoints: the leader hull visits the vessel file's waypoints."""
    zport, logs = free_port(), tmp_path / "logs"
    logs.mkdir()
    lead = write_vessel_config(tmp_path / "v2.toml", 2, "leader", [f"udpout:127.0.0.1:{free_port()}"], zport,
                               "lockstep", logs, {"LEAD_PATH": 2, "LEAD_SPEED_MS": 2.0, "LEAD_RADIUS_M": 15.0})
    lead.write_text(lead.read_text() + "[leader]\nwaypoints = [[40.0, 12.0], [40.0, 80.0], [0.0, 80.0]]\n")
    p = subprocess.run([cli("usv-autopilot"), "--config", str(lead), "--check-config"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "120",
                        "--wait-autopilots", "2", ready=False)
    aps = [start_autopilot(lead)]
    # the scenario's second hull has no autopilot: a scripted zero-command stand-in keeps lockstep going
    from plantproc import start_publisher

    aps.append(start_publisher(zport, 3, "--lockstep"))
    try:
        _, err = plant.communicate(timeout=180)
    finally:
        for a in aps:
            stop(a, signal.SIGTERM)
    assert plant.returncode == 0
    _, s2 = follower_log_metrics(logs / "autopilot-2.mcap", 2, 0.0, 0.0)
    st = s2["state"]
    cp = st[:, :2] + 10.0 * np.column_stack([np.cos(st[:, 2]), np.sin(st[:, 2])])
    for wx, wy in ((40.0, 80.0), (0.0, 80.0)):
        assert np.min(np.hypot(cp[:, 0] - wx, cp[:, 1] - wy)) < 15.0 + 1.0, (wx, wy)  # within the turn radius


def test_leader_role_flies_its_path_and_a_follower_follows_it_chain(tmp_path):
    """Vessel 2 runs the `leader` role on a plant hull (a line at 2 m/s); vessel 3 follows sysid 2."""
    zport, peer3, logs = free_port(), free_port(), tmp_path / "logs"
    logs.mkdir()
    lead = write_vessel_config(tmp_path / "v2.toml", 2, "leader", [f"udpout:127.0.0.1:{peer3}"], zport, "lockstep",
                               logs, {"LEAD_PATH": 0, "LEAD_SPEED_MS": 2.0, "LEAD_HDG_DEG": 90.0})
    foll = write_vessel_config(tmp_path / "v3.toml", 3, "follower", [f"udpin:127.0.0.1:{peer3}"], zport, "lockstep",
                               logs, {"FOLL_SYSID": 2, "FORM_DIST_M": 8.0, "FORM_ANG_DEG": -90.0})
    plant = start_plant(zport, "--scenario", "paper-line", "--pacing", "lockstep", "--duration", "60",
                        "--wait-autopilots", "2", ready=False)
    aps = [start_autopilot(lead), start_autopilot(foll)]
    try:
        _, err = plant.communicate(timeout=180)
    finally:
        for a in aps:
            stop(a, signal.SIGTERM)
    assert plant.returncode == 0 and "lockstep timeouts 0" in err
    m2, s2 = follower_log_metrics(logs / "autopilot-2.mcap", 2, 0.0, 0.0)
    st = s2["state"]
    # the leader's control point ends on its path: east-going line through its start point
    x0 = 0.1 + 10.0 * math.cos(math.pi / 2)  # control point (d = 10 m) x at start
    assert abs(st[-1, 0] + 10.0 * math.cos(st[-1, 2]) - x0) < 0.2, "on the line (cross-track)"
    assert abs(st[-1, 3] - 2.0) < 0.1 and abs(math.remainder(st[-1, 2] - math.pi / 2, 2 * math.pi)) < 0.05
    m3, s3 = follower_log_metrics(logs / "autopilot-3.mcap", 3, 8.0, -math.pi / 2)
    assert m3["settle_distance_s"] is not None and m3["rms_distance_m"] < 0.5, m3
