"""Issue 13, in pieces: spoofed leader fixes, the failsafe after a FOLL_SYSID change, storage faults.
The real-process versions are in test_hostile_processes.py."""

import math
from collections import Counter

import pytest
from pymavlink.dialects.v20 import common as mav

from autopilot.control import VesselState
from autopilot.geodesy import GeoOrigin
from autopilot.leader_gate import GateLimits, LeaderGate
from autopilot.leader_input import LeaderInput
from autopilot.leader_tracker import LeaderTracker
from autopilot.mavlink_vehicle import MavlinkVehicle
from autopilot.msgs import CommandMode
from autopilot.param_store import ParamEncoding, ParamStore
from autopilot.roles import make_role
from autopilot.config import Role as RoleName

ORIGIN = GeoOrigin(59.437, 10.479)
LIMITS = GateLimits(jump_m=20.0, speed_ms=15.0, accel_mss=5.0, disagree_s=1.0)
ENC = mav.MAVLink(None, srcSystem=1, srcComponent=1)


def _gpi_fields(x, y, psi, speed):
    lat, lon = ORIGIN.to_geodetic(x, y)
    vn, ve = speed * math.cos(psi), speed * math.sin(psi)
    return round(lat * 1e7), round(lon * 1e7), round(vn * 100), round(ve * 100), round(math.degrees(psi) % 360 * 100) % 36000


def _gpi_msg(x, y, psi, speed):
    lat, lon, vx, vy, hdg = _gpi_fields(x, y, psi, speed)
    return ENC.global_position_int_encode(0, lat, lon, 0, 0, vx, vy, 0, hdg)


def _line(t):  # the true leader: east at 2 m/s
    return 0.0, 2.0 * t, math.pi / 2, 2.0


def _gated_tracker():
    return LeaderTracker(ORIGIN, timeout_s=1.0, gate=LeaderGate(LIMITS))


def test_spoofed_jumps_far_positions_speeds_and_accelerations_are_rejected_by_reason():
    tr = _gated_tracker()
    far_lat, far_lon = -40.0, 150.0  # ~15 000 km from the origin
    spoofs = {
        "jump": lambda t: _gpi_fields(10_000.0, 2.0 * t, math.pi / 2, 2.0),  # 10 km north of the leader
        "far": lambda t: (int(far_lat * 1e7), int(far_lon * 1e7), 0, 200, 9000),
        "speed": lambda t: _gpi_fields(0.0, 2.0 * t, math.pi / 2, 40.0),
        "accel": lambda t: _gpi_fields(0.0, 2.0 * t, math.pi / 2, 4.0),  # +2 m/s in 0.1 s: 20 m/s2
    }
    worst = 0.0
    reasons = Counter()
    for k in range(100):  # 10 Hz for 10 s, a spoof after every true fix
        t = 0.1 * k
        assert tr.on_global_position_int(t, *_gpi_fields(*_line(t)))
        kind = list(spoofs)[k % 4]
        assert not tr.on_global_position_int(t + 0.01, *spoofs[kind](t + 0.01)), (kind, t)
        reasons[tr.last_rejection.reason] += 1
        est = tr.estimate(t + 0.05)
        if k < 10:  # within FS_LEAD_TMO_S of the first spoof: still flying on the true leader
            assert est is not None
            worst = max(worst, math.hypot(est.x_m - 0.0, est.y_m - 2.0 * (t + 0.05)))
        elif k > 10:  # rejections for longer than FS_LEAD_TMO_S: a disagreement, the leader is lost
            assert est is None, t
    assert worst < 0.05, worst
    assert reasons == {"jump": 50, "speed": 25, "accel": 25}, reasons  # "far" is a (huge) jump
    assert tr.rejected == 100


def test_disagreement_ends_one_timeout_after_the_last_rejection():
    tr = _gated_tracker()
    for k in range(41):  # 4 s of true fixes; spoofs from 1 s to 3 s
        t = 0.1 * k
        tr.on_global_position_int(t, *_gpi_fields(*_line(t)))
        if 10 <= k <= 30:
            tr.on_global_position_int(t + 0.01, *_gpi_fields(5000.0, 0.0, 0.0, 0.0))
        if k == 30:
            assert tr.estimate(t + 0.02) is None
    assert tr.gate.disagreeing(3.5) and not tr.gate.disagreeing(3.01 + 1.0 + 1e-6)
    est = tr.estimate(4.05)
    assert est is not None and est.y_m == pytest.approx(8.1, abs=0.05)


def test_a_short_burst_is_no_disagreement_and_a_quiet_leader_is_reacquired_where_it_went():
    tr = _gated_tracker()
    for k in range(10):
        tr.on_global_position_int(0.1 * k, *_gpi_fields(*_line(0.1 * k)))
    for j in range(5):  # 0.5 s of spoofs: rejected, but shorter than FS_LEAD_TMO_S
        assert not tr.on_global_position_int(0.9 + 0.1 * j, *_gpi_fields(-3000.0, 0.0, 0.0, 0.0))
    assert tr.estimate(1.35) is not None
    # the leader goes quiet for 20 s and comes back where a 2 m/s hull would be: taken
    assert tr.on_global_position_int(21.0, *_gpi_fields(*_line(21.0)))
    # one that comes back 5 km away after 1 s is not (FOLL_JUMP_M + a dt^2 / 2 = 22.5 m)
    assert not tr.on_global_position_int(22.0, *_gpi_fields(5000.0, 44.0, math.pi / 2, 2.0))


def _follower(tmp_path, **params):
    store = ParamStore(tmp_path / "p.json", params)
    sent = []
    vehicle = MavlinkVehicle(7, store, sent.append, armed=True)
    leader = LeaderInput(store, ORIGIN, False, lambda: 0.0, Counter())
    vehicle_change = leader.on_param_change
    role = make_role(RoleName.FOLLOWER, store, vehicle, leader)
    vehicle.modes = role.modes
    return store, vehicle, leader, role, sent, vehicle_change


def _texts(sent):
    return [(m.severity, m.text) for m in sent if m.get_type() == "STATUSTEXT"]


def test_leader_input_counts_by_reason_and_announces_once(tmp_path):
    store, vehicle, leader, role, sent, _ = _follower(tmp_path)
    counters = leader._counters
    own = VesselState(-5.0, 0.0, math.pi / 2, 2.0, 0.0, 0.0)
    for k in range(30):
        t = 0.1 * k
        leader._feed(_gpi_msg(*_line(t)), t)
        if k >= 5:
            leader._feed(_gpi_msg(10_000.0, 0.0, 0.0, 0.0), t + 0.01)
        est, _ = leader.snapshot(t + 0.02)
        role.plan(t + 0.02, own, est)
    texts = _texts(sent)
    assert counters["leader_jump"] == 25 and counters["rejected_input"] == 25
    rejected = [tx for sev, tx in texts if tx.startswith("leader fix rejected")]
    assert rejected == ["leader fix rejected: jump 10000 m"], texts
    assert sum(tx == "leader fixes disagree: leader lost" for _, tx in texts) == 1, texts
    assert any(tx.startswith("FAILSAFE leader lost") for _, tx in texts) and role.failsafe


def test_continue_failsafe_after_a_new_foll_sysid_holds_instead_of_raising(tmp_path):
    store, vehicle, leader, role, sent, on_change = _follower(tmp_path, FS_LEAD_ACT=2)
    own = VesselState(-5.0, 0.0, math.pi / 2, 2.0, 0.0, 0.0)
    for k in range(10):
        t = 0.1 * k
        leader._feed(_gpi_msg(*_line(t)), t)
        role.plan(t, own, leader.snapshot(t)[0])
    plan = role.plan(2.0, own, leader.snapshot(2.0)[0])  # lost: continue on the last leader motion
    assert plan.mode is CommandMode.COMMAND_MODE_FORMATION and plan.target.y_m == pytest.approx(4.0, abs=0.05)
    store.set("FOLL_SYSID", 3)
    on_change("FOLL_SYSID")  # a new tracker without a fix: nothing to continue on
    for t in (2.02, 2.04, 2.06):
        plan = role.plan(t, own, leader.snapshot(t)[0])
        assert plan.mode is CommandMode.COMMAND_MODE_HOLD and plan.target is not None


def test_a_second_recorder_on_the_same_path_writes_a_new_file_and_truncates_nothing(tmp_path):
    from autopilot.recorder import McapRecorder
    from autopilot.records import stop_message
    from gcs_tools.mcap_files import McapLog, autopilot_files

    paths = []
    for run in range(3):
        rec = McapRecorder(tmp_path / "autopilot-2.mcap")
        for k in range(10 * (run + 1)):
            rec.write("usv/2/cmd", stop_message(2, k, epoch=1), k)
        rec.close()
        paths.append(rec.path)
    assert [p.name for p in paths] == ["autopilot-2.mcap", "autopilot-2-r1.mcap", "autopilot-2-r2.mcap"]
    assert [len(McapLog(p).read_all()) for p in paths] == [10, 20, 30], "every start's file kept whole"
    (tmp_path / "autopilot-10.mcap").write_bytes(b"")
    assert autopilot_files(tmp_path) == {2: paths, 10: [tmp_path / "autopilot-10.mcap"]}


# --- storage ----------------------------------------------------------------------------
def _break_dir(path):
    """The parameter file's directory replaced by a plain file: every save fails with an
    OSError, even as root (who ignores permissions)."""
    import shutil

    shutil.rmtree(path)
    path.write_text("not a directory\n")


def test_a_parameter_the_disk_refuses_is_not_applied_and_the_protocol_says_so(tmp_path):
    from autopilot.mavlink_params import ParamProtocol
    from autopilot.param_store import ParamStorageError

    d = tmp_path / "params"
    store = ParamStore(d / "p.json")
    store.set("FORM_DIST_M", 6.0)
    _break_dir(d)
    with pytest.raises(ParamStorageError, match="FORM_DIST_M: not stored"):
        store.set("FORM_DIST_M", 7.0)
    assert store.get("FORM_DIST_M") == 6.0, "not applied: a restart would not have it"
    sent, texts, counters = [], [], Counter()
    proto = ParamProtocol(store, mav.MAVLink(None, 7, 1), sent.append, lambda t, s=6: texts.append((s, t)), counters,
                          ParamEncoding.C_CAST)
    proto._param_set("FORM_DIST_M", 8.0, mav.MAV_PARAM_TYPE_REAL32)
    echo = [m for m in sent if m.get_type() == "PARAM_VALUE"]
    assert len(echo) == 1 and echo[0].param_value == 6.0, "the old value echoed"
    assert texts == [(mav.MAV_SEVERITY_ERROR, "PARAM_SET FORM_DIST_M: not stored (File exists)")], texts
    assert counters["param_store_failed"] == 1 and counters["rejected_param"] == 0


@pytest.mark.parametrize("content", [b"{not json", b"\xff\xfe garbage", b"[1, 2]"])
def test_a_corrupt_parameter_file_is_moved_aside_not_overwritten(tmp_path, content):
    path = tmp_path / "params.json"
    path.write_bytes(content)
    store = ParamStore(path)
    assert store.get("FORM_DIST_M") == 5.0
    aside = list(tmp_path.glob("params.json.corrupt-*"))
    assert len(aside) == 1 and aside[0].read_bytes() == content, "the operator's file is kept as it was"
    assert "unreadable" in store.load_errors[0] and f"kept as {aside[0].name}" in store.load_errors[0]
    store.set("FORM_DIST_M", 6.0)  # the next set writes a fresh file, the corrupt one stays aside
    assert ParamStore(path).get("FORM_DIST_M") == 6.0 and aside[0].read_bytes() == content


def test_a_corrupt_file_that_cannot_be_moved_aside_is_never_overwritten(tmp_path, monkeypatch):
    from autopilot import param_store
    from autopilot.param_store import ParamStorageError

    path = tmp_path / "params.json"
    path.write_text("{not json")

    def no_rename(a, b):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(param_store.os, "rename", no_rename)
    store = ParamStore(path)
    assert "parameter changes will not be stored" in store.load_errors[0]
    with pytest.raises(ParamStorageError):
        store.set("FORM_DIST_M", 6.0)
    assert path.read_text() == "{not json"


# --- validation -------------------------------------------------------------------------
GOOD_VESSEL = """[vehicle]
sysid = 2
role = "follower"
[mavlink]
endpoints = ["udpout:127.0.0.1:14550", "udpin:127.0.0.1:14602"]
[zenoh]
endpoint = "tcp/127.0.0.1:7447"
[loop]
rate_hz = 50.0
pacing = "realtime"
[paths]
log_dir = "logs"
[geodesy]
origin_lat_deg = 59.437
origin_lon_deg = 10.479
"""
VEHICLE_TABLE = '[vehicle]\nsysid = 2\nrole = "follower"\n'


@pytest.mark.parametrize("text, field", [
    ("vehicle = 5\n" + GOOD_VESSEL.replace(VEHICLE_TABLE, ""), "vehicle: expected a table"),
    ("params = 3\n" + GOOD_VESSEL, "params: expected a table"),
    ("leader = \"x\"\n" + GOOD_VESSEL, "leader: expected a table"),
    (GOOD_VESSEL.replace("udpout:127.0.0.1:14550", "udpout:127.0.0.1:99999"), "'udpout:127.0.0.1:99999'"),
    (GOOD_VESSEL.replace("udpin:127.0.0.1:14602", "udpin:127.0.0.1:abc"), "'udpin:127.0.0.1:abc'"),
    (GOOD_VESSEL.replace("tcp/127.0.0.1:7447", "tcp/127.0.0.1:70000"), "zenoh.endpoint"),
    (GOOD_VESSEL.replace('endpoint = "tcp/127.0.0.1:7447"', 'endpoint = "tcp/127.0.0.1:7447"\nnamespace = "a/b"'),
     "zenoh.namespace"),
    (GOOD_VESSEL.replace("[zenoh]", 'signing_key_file = "no-such.key"\n[zenoh]'), "mavlink.signing_key_file"),
    (GOOD_VESSEL.encode() + b"# caf\xe9 in Latin-1\n", "not UTF-8"),
])
def test_check_config_names_each_bad_field_on_one_line_and_exits_2(tmp_path, text, field):
    import subprocess

    from conftest import cli

    cfg = tmp_path / "v.toml"
    (cfg.write_bytes if isinstance(text, bytes) else cfg.write_text)(text)
    p = subprocess.run([cli("usv-autopilot"), "--config", str(cfg), "--check-config"], capture_output=True,
                       text=True, timeout=60)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and field in lines[0], p.stderr
    assert lines[0].startswith("usv-autopilot: config error:") and "Traceback" not in p.stderr


def test_the_good_vessel_file_passes(tmp_path):
    from autopilot.config import load

    (tmp_path / "v.toml").write_text(GOOD_VESSEL)
    assert load(tmp_path / "v.toml").endpoints[1] == "udpin:127.0.0.1:14602"


def test_an_infinite_limit_over_mavlink_is_refused(tmp_path):
    from autopilot.mavlink_params import ParamProtocol

    store = ParamStore(None)
    sent, texts, counters = [], [], Counter()
    proto = ParamProtocol(store, mav.MAVLink(None, 7, 1), sent.append, lambda t, s=6: texts.append(t), counters,
                          ParamEncoding.C_CAST)
    for bad in (math.inf, -math.inf):
        proto._param_set("TAU_U_MAX_N", bad, mav.MAV_PARAM_TYPE_REAL32)
    assert store.get("TAU_U_MAX_N") == 2e5 and counters["rejected_param"] == 2
    assert [m.param_value for m in sent] == [2e5, 2e5] and all("not finite" in t for t in texts), texts


def test_a_parameter_file_that_cannot_be_read_is_left_alone_and_never_overwritten(tmp_path):
    from autopilot.param_store import ParamStorageError

    path = tmp_path / "params.json"
    path.mkdir()  # unreadable as a file, even for root
    store = ParamStore(path)
    assert "unreadable" in store.load_errors[0] and "will not be stored" in store.load_errors[0]
    with pytest.raises(ParamStorageError):
        store.set("FORM_DIST_M", 6.0)
    assert path.is_dir() and not list(tmp_path.glob("*.corrupt-*"))


# --- signing ----------------------------------------------------------------------------
def _signer(key, timestamp, sysid=255, compid=190):
    m = mav.MAVLink(None, sysid, compid)
    m.signing.secret_key, m.signing.sign_outgoing, m.signing.link_id, m.signing.timestamp = key, True, 0, timestamp
    return m


def test_a_wrong_key_frame_from_the_future_does_not_block_the_true_gcs(caplog):
    import hashlib
    import logging
    import types

    from autopilot.mavlink_link import check_signature_first

    key, wrong = hashlib.sha256(b"right").digest(), hashlib.sha256(b"wrong").digest()
    t0 = 50_000_000_000_000  # 10 us units since 2015: late 2030
    vehicle = mav.MAVLink(None, 7, 1)
    vehicle.signing.secret_key, vehicle.signing.timestamp = key, t0
    vehicle.signing.allow_unsigned_callback = lambda m, msg_id: msg_id != mav.MAVLINK_MSG_ID_PARAM_SET
    vehicle.check_signature = types.MethodType(check_signature_first, vehicle)
    gcs, attacker = _signer(key, t0 + 100), _signer(wrong, t0 + 10**12)  # the attacker: ~4 months ahead

    def param_set(signer, value):
        return bytearray(signer.param_set_encode(7, 1, b"FORM_DIST_M", value, mav.MAV_PARAM_TYPE_REAL32).pack(signer))

    with caplog.at_level(logging.INFO):
        for k in range(3):
            with pytest.raises(mav.MAVError, match="Invalid signature"):
                vehicle.decode(param_set(attacker, 99.0 + k))
        good = param_set(gcs, 6.0)
        assert vehicle.decode(bytearray(good)).param_value == 6.0, "the true GCS still gets through"
        with pytest.raises(mav.MAVError):
            vehicle.decode(bytearray(good))  # and a replay of its frame does not
        assert vehicle.decode(param_set(gcs, 7.0)).param_value == 7.0
    assert not [r for r in caplog.records if r.name.startswith("pymavlink")], "no log line per bad frame"


def test_lockstep_leader_messages_stamped_far_ahead_are_dropped_not_kept_for_ever(tmp_path):
    import threading

    store = ParamStore(None)
    counters = Counter()
    leader = LeaderInput(store, ORIGIN, True, lambda: 0.0, counters)
    stop = threading.Event()
    leader.advance_to(1_000_000_000, stop)  # the first tick, at sim time 1 s

    def gpi(t_ms, x):
        lat, lon, vx, vy, hdg = _gpi_fields(x, 2.0, math.pi / 2, 2.0)
        m = ENC.global_position_int_encode(t_ms, lat, lon, 0, 0, vx, vy, 0, hdg)
        return mav.MAVLink(None).parse_buffer(m.pack(ENC))[0]

    leader.handle(gpi(1000, 0.0))  # the true leader, stamped at this tick
    for k in range(1000):  # forged: stamped 49 days ahead
        leader.handle(gpi(2**32 - 1 - k, 10_000.0))
    assert len(leader._pending) == 1 and counters["leader_future_stamp"] == 1000
    assert leader._watermark_ns == 1_000_000_000, "the lockstep wait still waits for the true leader"
    leader.advance_to(1_020_000_000, stop)
    est, _ = leader.snapshot(1.02)
    assert est is not None and abs(est.x_m) < 0.1


# --- udpin endpoints (udp_guard.py) ---------------------------------------------------------
def _udpin_link(policy):
    import socket

    from autopilot.mavlink_link import MavlinkLink
    from plantproc import free_port

    port = free_port()
    got = []
    link = MavlinkLink(7, [f"udpin:127.0.0.1:{port}"], Counter(), udpin_policy=policy)
    link.start(got.append)

    def sock():
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.3)
        return s
    return link, port, got, sock


def _hb(sysid=255):
    return mav.MAVLink(None, srcSystem=sysid, srcComponent=190).heartbeat_encode(6, 8, 0, 0, 0).pack(
        mav.MAVLink(None, srcSystem=sysid, srcComponent=190))


def _replies(s) -> int:
    import socket

    n = 0
    try:
        while True:
            s.recv(2048)
            n += 1
    except socket.timeout:
        return n


def test_udpin_replies_only_to_a_bounded_expiring_set_of_sources_that_spoke_mavlink():
    import time

    from autopilot.udp_guard import UdpinPolicy

    link, port, got, sock = _udpin_link(UdpinPolicy(max_clients=3, client_timeout_s=1.0))
    try:
        garbage, gcss = sock(), [sock() for _ in range(5)]
        for s in gcss:
            s.sendto(_hb(), ("127.0.0.1", port))
        end = time.monotonic() + 3
        beats = lambda: sum(m.get_type() == "HEARTBEAT" for m in got)  # noqa: E731
        while beats() < 5 and time.monotonic() < end:
            time.sleep(0.02)
        assert beats() == 5
        garbage.sendto(b"\xfd" + bytes(range(40)), ("127.0.0.1", port))  # parses as an unknown id, unchecked
        time.sleep(0.2)
        link.send(mav.MAVLink(None, 7, 1).heartbeat_encode(11, 3, 0, 0, 4))
        assert [_replies(s) for s in gcss] == [0, 0, 1, 1, 1], "the three most recently heard"
        assert _replies(garbage) == 0, "a source of garbage is never replied to"
        assert link.counters["udpin_evicted"] == 2
        time.sleep(1.1)  # every client silent past client_timeout_s
        link.send(mav.MAVLink(None, 7, 1).heartbeat_encode(11, 3, 0, 0, 4))
        assert sum(_replies(s) for s in gcss) == 0
        gcss[0].sendto(_hb(), ("127.0.0.1", port))  # speaks again: replied to again
        time.sleep(0.2)
        link.send(mav.MAVLink(None, 7, 1).heartbeat_encode(11, 3, 0, 0, 4))
        assert _replies(gcss[0]) == 1
    finally:
        link.close()


def test_udpin_drops_a_flooding_source_beyond_its_rate_before_parsing():
    import time

    from autopilot.udp_guard import UdpinPolicy

    policy = UdpinPolicy(rate_hz=200.0, burst=100.0)
    link, port, got, sock = _udpin_link(policy)
    try:
        flood, gcs = sock(), sock()
        t0 = time.monotonic()
        for _ in range(3000):
            flood.sendto(_hb(200), ("127.0.0.1", port))
        gcs.sendto(_hb(255), ("127.0.0.1", port))
        time.sleep(0.5)
        elapsed = time.monotonic() - t0
        from_flood = sum(1 for m in got if m.get_srcSystem() == 200)
        assert from_flood <= policy.burst + policy.rate_hz * elapsed + 1, (from_flood, elapsed)
        limited = link.counters["rate_limited"]  # the rest the kernel dropped (socket buffer full)
        assert 1000 <= limited <= 3000 - from_flood, (limited, from_flood)
        assert any(m.get_srcSystem() == 255 for m in got), "another source is not starved by the flood"
    finally:
        link.close()


def test_udpin_policy_rejects_bounds_that_are_not_positive():
    from autopilot.udp_guard import UdpinPolicy

    for bad in ({"max_clients": 0}, {"client_timeout_s": 0.0}, {"rate_hz": float("nan")}, {"burst": 0.0}):
        with pytest.raises(ValueError, match="udpin policy"):
            UdpinPolicy(**bad)


def test_signing_store_persists_and_survives_a_corrupt_file(tmp_path, caplog):
    from autopilot.signing_store import NEW_STREAM_WINDOW, SigningStore

    path, t0 = tmp_path / "params-7.signing.json", 50_000_000_000_000
    a = SigningStore(path, now=t0)
    assert a.accept((0, 255, 190), t0 + 10) and not a.accept((0, 255, 190), t0 + 10), "a replay"
    assert a.accept((1, 255, 190), t0 + 5), "another link id is another stream"
    a.save()
    b = SigningStore(path, now=t0 - 10**9)  # after a restart, even with a clock that went back
    assert b.timestamp == t0 + 10
    assert not b.accept((0, 255, 190), t0 + 10) and not b.accept((1, 255, 190), t0 + 5)
    assert not b.accept((0, 1, 1), t0 + 10 - NEW_STREAM_WINDOW - 1), "a new stream a minute behind"
    assert b.accept((0, 255, 190), t0 + 11)
    path.write_text("{not json")
    with caplog.at_level("WARNING"):
        c = SigningStore(path, now=t0)
    assert "unreadable" in caplog.text and c.streams == {} and c.accept((0, 255, 190), t0 + 1)


def test_leader_input_takes_lead_fade_s_from_the_table_and_its_changes(tmp_path):
    store, _, leader, _, _, vehicle_change = _follower(tmp_path, LEAD_FADE_S=2.0)
    assert store.get("LEAD_FADE_S") == 2.0 and leader.tracker.fade_s == 2.0
    store.set("LEAD_FADE_S", 0.0)
    vehicle_change("LEAD_FADE_S")
    assert leader.tracker.fade_s == 0.0
    assert ParamStore.default("LEAD_FADE_S") == math.inf  # dead reckoning past LEAD_EXTRAP_S
