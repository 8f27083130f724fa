"""Unit tests of the vehicle pieces of issue 11, each on its own (messages through a real
pymavlink encoder and parser, no sockets): the mission protocol with its timeouts, modes and
arming refusals, station keeping, the battery model, SYS_STATUS bits, pre-arm checks."""

import math
from collections import Counter

import pytest
from pymavlink.dialects.v20 import common as mav

from autopilot.battery import SimulatedBattery
from autopilot.control import VesselState
from autopilot.mavlink_mission import ITEM_RETRIES, ITEM_TIMEOUT_S, MissionProtocol
from autopilot.mavlink_streams import Telemetry
from autopilot.mavlink_vehicle import MavlinkVehicle
from autopilot.mission import Mission, arrival_times_s
from autopilot.param_store import ParamStore
from autopilot.paths import Waypoints
from autopilot.prearm import PreArm
from autopilot.roles import HoldPoint
from autopilot.telemetry_encode import cell_voltages_mv, sensor_bits
from autopilot.vehicle_modes import Mode

GCS = mav.MAVLink(None, srcSystem=255, srcComponent=190)


def wire(msg):
    """Through the wire: packed by the GCS's encoder, parsed back (so it has its header)."""
    return mav.MAVLink(None).parse_buffer(msg.pack(GCS))[0]


class Sink:
    def __init__(self):
        self.out = []

    def __call__(self, msg):
        self.out.append(wire(msg) if hasattr(msg, "pack") else msg)

    def of(self, t):
        return [m for m in self.out if m.get_type() == t]


def _protocol(tmp_path):
    sink, texts = Sink(), []
    p = MissionProtocol(Mission(tmp_path / "m.json"), mav.MAVLink(None, 7, 1), sink,
                        lambda t, s=6: texts.append(t), Counter(), lambda: (59.437, 10.479))
    return p, sink, texts


def _item(seq, lat=59.4375, lon=10.4795, command=mav.MAV_CMD_NAV_WAYPOINT, frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
    return wire(GCS.mission_item_int_encode(7, 1, seq, frame, command, 0, 1, 0, 0, 0, math.nan,
                                            int(lat * 1e7), int(lon * 1e7), 0.0))


def test_mission_upload_download_persist_and_clear(tmp_path):
    p, sink, texts = _protocol(tmp_path)
    p.handle(wire(GCS.mission_count_encode(7, 1, 3)), 0.0)
    assert [m.seq for m in sink.of("MISSION_REQUEST_INT")] == [0]
    for seq in range(3):
        p.handle(_item(seq, lat=59.4 + seq * 0.001), 0.1)
    assert [m.seq for m in sink.of("MISSION_REQUEST_INT")] == [0, 1, 2]
    assert sink.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_ACCEPTED
    assert [round(i.lat_deg, 4) for i in p.mission.items] == [59.401, 59.402]  # item 0 is home, not flown
    again = Mission(tmp_path / "m.json")  # persisted, as a restart reads it
    assert [i.lat_deg for i in again.items] == [i.lat_deg for i in p.mission.items] and again.current == 1
    p.handle(wire(GCS.mission_request_list_encode(7, 1)), 0.2)
    assert sink.of("MISSION_COUNT")[-1].count == 3
    for seq in range(3):
        p.handle(wire(GCS.mission_request_int_encode(7, 1, seq)), 0.3)
    items = sink.of("MISSION_ITEM_INT")
    assert [(m.seq, m.x) for m in items] == [(0, 594370000), (1, 594010000), (2, 594020000)]
    p.handle(wire(GCS.mission_request_int_encode(7, 1, 3)), 0.3)
    assert sink.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_INVALID_SEQUENCE
    p.handle(wire(GCS.mission_clear_all_encode(7, 1)), 0.4)
    assert p.mission.items == () and Mission(tmp_path / "m.json").items == ()


def test_mission_upload_retries_then_gives_up_keeping_the_stored_mission(tmp_path):
    p, sink, texts = _protocol(tmp_path)
    p.handle(wire(GCS.mission_count_encode(7, 1, 2)), 0.0)
    p.handle(_item(0), 0.1)
    p.handle(_item(1), 0.2)
    stored = p.mission.items
    p.handle(wire(GCS.mission_count_encode(7, 1, 3)), 10.0)
    p.handle(_item(0), 10.1)
    t = 10.1
    for k in range(ITEM_RETRIES):
        t += ITEM_TIMEOUT_S + 0.01
        p.tick(t)
        assert sink.of("MISSION_REQUEST_INT")[-1].seq == 1, "the unanswered request is sent again"
    n_req = len(sink.of("MISSION_REQUEST_INT"))
    p.tick(t + ITEM_TIMEOUT_S + 0.01)
    assert len(sink.of("MISSION_REQUEST_INT")) == n_req
    assert sink.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_OPERATION_CANCELLED
    assert p.mission.items == stored and any("timed out" in x for x in texts)


def test_mission_items_we_cannot_fly_end_the_upload_with_the_matching_result(tmp_path):
    cases = [(dict(command=mav.MAV_CMD_NAV_LOITER_UNLIM), mav.MAV_MISSION_UNSUPPORTED),
             (dict(frame=mav.MAV_FRAME_LOCAL_NED), mav.MAV_MISSION_UNSUPPORTED_FRAME),
             (dict(lat=95.0), mav.MAV_MISSION_INVALID_PARAM5_X), (dict(lon=190.0), mav.MAV_MISSION_INVALID_PARAM6_Y)]
    for kwargs, result in cases:
        p, sink, _ = _protocol(tmp_path)
        p.handle(wire(GCS.mission_count_encode(7, 1, 2)), 0.0)
        p.handle(_item(0), 0.1)
        p.handle(_item(1, **kwargs), 0.2)
        assert sink.of("MISSION_ACK")[-1].type == result, kwargs
        assert p.mission.items == ()
    p, sink, _ = _protocol(tmp_path)
    p.handle(wire(GCS.mission_count_encode(7, 1, 2)), 0.0)
    p.handle(_item(1), 0.1)  # out of sequence: the expected item is asked for again
    assert [m.seq for m in sink.of("MISSION_REQUEST_INT")] == [0, 0]
    p.handle(wire(GCS.mission_count_encode(7, 1, 2, mav.MAV_MISSION_TYPE_FENCE)), 0.2)
    assert sink.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_UNSUPPORTED


def test_arrival_times_are_where_the_path_passes_each_waypoint():
    pts = [(0.0, 0.0), (40.0, 10.0), (40.0, 80.0), (0.0, 90.0)]
    speed, radius = 2.0, 10.0
    path = Waypoints(tuple(pts), speed, radius)
    times = arrival_times_s(pts, speed, radius)
    heading = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(pts, pts[1:])]
    for i, t in enumerate(times):
        x, y = path.state(t)[:2]
        if i + 1 < len(pts) - 1:  # interior: the middle of the turn, R / cos(theta / 2) - R from it
            theta = abs(math.remainder(heading[i + 1] - heading[i], 2 * math.pi))
            want = radius / math.cos(theta / 2) - radius
        else:
            want = 0.0
        assert math.dist((x, y), pts[i + 1]) == pytest.approx(want, abs=1e-6), i


def _vehicle(tmp_path, **kw):
    sink = Sink()
    v = MavlinkVehicle(7, ParamStore(None), sink, **kw)
    texts = lambda: [m.text for m in sink.of("STATUSTEXT")]  # noqa: E731
    return v, sink, texts


def _cmd(v, sink, command, *params):
    p = list(params) + [0.0] * (7 - len(params))
    v.handle(wire(GCS.command_long_encode(7, 1, command, 0, *p)), 0.0)
    return sink.of("COMMAND_ACK")[-1].result


def test_modes_refused_by_name_never_replaced(tmp_path):
    v, sink, texts = _vehicle(tmp_path)
    v.modes = frozenset({Mode.MANUAL, Mode.HOLD, Mode.FOLLOW})
    assert _cmd(v, sink, mav.MAV_CMD_DO_SET_MODE, 1, 4) == mav.MAV_RESULT_ACCEPTED and v.mode is Mode.HOLD
    assert _cmd(v, sink, mav.MAV_CMD_DO_SET_MODE, 1, 11) == mav.MAV_RESULT_UNSUPPORTED  # RTL
    assert _cmd(v, sink, mav.MAV_CMD_DO_SET_MODE, 1, 10) == mav.MAV_RESULT_UNSUPPORTED  # AUTO: not a follower's
    assert _cmd(v, sink, mav.MAV_CMD_DO_SET_MODE, 1, 2) == mav.MAV_RESULT_DENIED  # no such ArduRover mode
    assert _cmd(v, sink, mav.MAV_CMD_DO_SET_MODE, 1, math.nan) == mav.MAV_RESULT_DENIED
    assert v.mode is Mode.HOLD and any("RTL not available" in t for t in texts())
    for c in (mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, mav.MAV_CMD_NAV_LAND, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_MISSION_START):
        assert _cmd(v, sink, c) == mav.MAV_RESULT_UNSUPPORTED, c
    assert v.mode is Mode.HOLD and len(sink.of("COMMAND_ACK")) == 9, "one ACK per command"


def test_arming_runs_the_prearm_checks_and_a_virtual_leader_cannot_disarm(tmp_path):
    v, sink, texts = _vehicle(tmp_path)
    v.prearm = lambda: [(mav.MAV_RESULT_TEMPORARILY_REJECTED, "no leader fix (sysid 1)")]
    assert _cmd(v, sink, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_TEMPORARILY_REJECTED
    assert not v.armed and "PreArm: no leader fix (sysid 1)" in texts()
    assert _cmd(v, sink, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196) == mav.MAV_RESULT_ACCEPTED and v.armed  # forced
    assert _cmd(v, sink, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0.5) == mav.MAV_RESULT_DENIED
    v.can_disarm = False
    assert _cmd(v, sink, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0) == mav.MAV_RESULT_UNSUPPORTED and v.armed
    v.heartbeat(False)
    hb = sink.of("HEARTBEAT")[-1]
    assert hb.autopilot == mav.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == mav.MAV_TYPE_SURFACE_BOAT


def test_follower_answers_uploads_unsupported_and_home_on_request(tmp_path):
    v, sink, texts = _vehicle(tmp_path)
    v.handle(wire(GCS.mission_count_encode(7, 1, 3)), 0.0)
    assert sink.of("MISSION_ACK")[-1].type == mav.MAV_MISSION_UNSUPPORTED
    assert _cmd(v, sink, mav.MAV_CMD_GET_HOME_POSITION) == mav.MAV_RESULT_TEMPORARILY_REJECTED  # no fix yet
    v.tick(0.0, Telemetry(0, 59.5, 10.5))
    assert _cmd(v, sink, mav.MAV_CMD_GET_HOME_POSITION) == mav.MAV_RESULT_ACCEPTED
    assert _cmd(v, sink, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION) == mav.MAV_RESULT_ACCEPTED
    assert [m.latitude for m in sink.of("HOME_POSITION")][-2:] == [595000000, 595000000]


def test_every_entry_into_hold_takes_a_new_point():
    h = HoldPoint()
    a, b = VesselState(0.0, 0.0, 0.0, 2.0, 0, 0), VesselState(300.0, 0.0, 0.0, 2.0, 0, 0)
    xy = lambda s: (s.x_m, s.y_m)  # noqa: E731
    h.start_tick()
    assert xy(h.target(a, 10.0)) == (10.0, 0.0)
    h.start_tick()
    assert xy(h.target(b, 10.0)) == (10.0, 0.0), "a hold goes on: the same point"
    h.start_tick()  # a tick that does not hold (FOLLOW, disarmed, ...)
    h.start_tick()
    assert xy(h.target(b, 10.0)) == (310.0, 0.0), "a new hold: where the boat is now"


def test_battery_model_energy_sag_and_low_flag():
    s = ParamStore(None, {"BATT_CAP_KWH": 1.0, "BATT_R_OHM": 0.0, "BATT_HOTEL_KW": 0.0, "BATT_PROP_EFF": 0.5})
    b = SimulatedBattery(s)
    for _ in range(1800):  # 10 kN at 5 m/s = 50 kW shaft -> 100 kW electrical, for 18 s = 0.5 kWh
        b.update(0.01, 1e4, 5.0)
    r = b.reading()
    assert r.remaining_pct == pytest.approx(50.0, abs=0.01)
    assert r.voltage_v == pytest.approx((576.0 + 806.4) / 2, rel=1e-3) and not r.low
    s2 = ParamStore(None, {"BATT_R_OHM": 0.1, "BATT_HOTEL_KW": 0.0, "BATT_PROP_EFF": 1.0})
    b2 = SimulatedBattery(s2)
    b2.update(0.01, 1e5, 1.0)  # 100 kW: I = (V - sqrt(V^2 - 4RP)) / 2R; V I = P
    r2 = b2.reading()
    assert r2.voltage_v * r2.current_a == pytest.approx(1e5, rel=1e-9) and r2.voltage_v < 806.4 - 10.0
    s3 = ParamStore(None, {"BATT_CAP_KWH": 0.1, "BATT_LOW_PCT": 50.0, "BATT_HOTEL_KW": 100.0})
    b3 = SimulatedBattery(s3)
    for _ in range(200):
        b3.update(0.01, 0.0, 0.0)
    assert b3.reading().low and b3.reading().remaining_pct < 50.0


def test_big_pack_voltage_is_split_over_cells_as_the_spec_says():
    main, ext = cell_voltages_mv(806.4)
    assert all(c <= 65534 for c in main + ext) and main[0] == 65534
    total = sum(c for c in main if c != 65535) + sum(c for c in ext if c != 0)  # MAVProxy's and MAVSDK's sum
    assert total == 806400
    assert cell_voltages_mv(12.6) == ([12600] + [65535] * 9, [0, 0, 0, 0])


def test_sys_status_bits_say_only_what_is_true():
    t = Telemetry(0, 59.4, 10.4, fix_type=6, commands=True, armed=True, prearm_ok=True)
    present, enabled, health = sensor_bits(t)
    gps, fence = mav.MAV_SYS_STATUS_SENSOR_GPS, mav.MAV_SYS_STATUS_GEOFENCE
    assert present & gps and health & gps and health & mav.MAV_SYS_STATUS_PREARM_CHECK
    assert not present & fence and health & fence  # no fence, so no breach
    assert not present & mav.MAV_SYS_STATUS_SENSOR_BATTERY  # no battery source: not claimed
    stale = sensor_bits(Telemetry(0, 59.4, 10.4, fix_type=1, commands=False))
    assert not stale[2] & gps and not stale[0] & mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS


def test_prearm_checks_and_their_results():
    s = ParamStore(None, {"TAU_U_MAX_N": math.inf})
    age, fresh = [math.inf], [False]
    pa = PreArm(2, s, own_age_s=lambda: age[0], leader_fresh=lambda: fresh[0], battery=lambda: None, load_errors=[])
    got = dict((why, res) for res, why in pa.failures())
    assert got == {"no own state yet": mav.MAV_RESULT_TEMPORARILY_REJECTED, "TAU_U_MAX_N unlimited": mav.MAV_RESULT_FAILED,
                   "no leader fix (sysid 1)": mav.MAV_RESULT_TEMPORARILY_REJECTED}
    s.set("TAU_U_MAX_N", 2e5)
    age[0], fresh[0] = 0.01, True
    assert pa.failures() == []
    age[0] = 5.0
    s.set("ARMING_CHECK", 0)
    assert pa.failures() == [], "ARMING_CHECK = 0: no checks"


def test_mission_flight_reports_each_waypoint_reached_then_completes(tmp_path):
    from autopilot.geodesy import GeoOrigin
    from autopilot.mission import MissionItem, MissionState
    from autopilot.roles import MissionFlight

    p, sink, _ = _protocol(tmp_path)
    o = GeoOrigin(59.437, 10.479)
    local = [(40.0, 0.0), (40.0, 60.0), (0.0, 60.0)]
    p.mission.replace([MissionItem(*o.to_geodetic(x, y)) for x, y in local])
    f = MissionFlight(p, o, ParamStore(None, {"LEAD_SPEED_MS": 2.0, "LEAD_RADIUS_M": 10.0}))
    assert f.start(0.0, (0.0, 0.0)) is None and p.mission.state is MissionState.ACTIVE and not f.stale
    reached, t, end = [], 0.0, None
    while t < 200.0 and end is None:
        t += 0.02
        tgt = f.target(t)
        reached = [m.seq for m in sink.of("MISSION_ITEM_REACHED")]
        if tgt is None:
            end = t
    assert reached == [1, 2, 3] and p.mission.state is MissionState.COMPLETE
    assert end == pytest.approx(arrival_times_s([(0.0, 0.0)] + local, 2.0, 10.0)[-1], abs=0.03)
    assert sink.of("MISSION_CURRENT")[-1].mission_state == MissionState.COMPLETE
    p.mission.set_current(2)  # the GCS moves the current item: the flight must be rebuilt
    assert f.stale


def test_ftp_request_gets_an_immediate_nak_so_gcs_fall_back_to_params(tmp_path):
    """MAVProxy's ``param fetch`` opens @PARAM/param.pck by FTP first; we have no FTP server."""
    import struct

    from autopilot.mavlink_ftp import ERR_UNKNOWN_COMMAND, HEADER, OP_NAK

    v, sink, _ = _vehicle(tmp_path)
    open_ro = HEADER.pack(41, 0, 4, 12, 0, 0, 0, 0) + b"@PARAM/param.pck"  # OpenFileRO
    v.handle(wire(GCS.file_transfer_protocol_encode(0, 7, 1, list(open_ro.ljust(251, b"\0")))), 0.0)
    (reply,) = sink.of("FILE_TRANSFER_PROTOCOL")
    seq, session, opcode, size, req_opcode, _b, _p, offset = HEADER.unpack_from(bytes(reply.payload))
    assert (seq, opcode, size, req_opcode, offset) == (42, OP_NAK, 1, 4, 0)
    assert bytes(reply.payload)[HEADER.size] == ERR_UNKNOWN_COMMAND
    assert (reply.target_system, reply.target_component) == (GCS.srcSystem, GCS.srcComponent)
    # another vessel's request, and a NAK echoed back at us, get no answer
    v.handle(wire(GCS.file_transfer_protocol_encode(0, 8, 1, list(open_ro.ljust(251, b"\0")))), 0.0)
    nak = struct.pack("<HBBBBBBI", 1, 0, OP_NAK, 1, 4, 0, 0, 0) + bytes([ERR_UNKNOWN_COMMAND])
    v.handle(wire(GCS.file_transfer_protocol_encode(0, 7, 1, list(nak.ljust(251, b"\0")))), 0.0)
    assert len(sink.of("FILE_TRANSFER_PROTOCOL")) == 1
    assert v.counters["ftp_nak"] == 1 and v.counters["dropped_wrong_target"] == 1
    assert v.counters["rejected_ftp"] == 1


def test_param_list_requests_are_paced_not_amplified(tmp_path):
    """A flood of PARAM_REQUEST_LIST gets one list per PARAM_LIST_MIN_INTERVAL_S, never one per
    request; a request inside the interval is deferred, not lost."""
    import time

    from autopilot.mavlink_params import PARAM_LIST_MIN_INTERVAL_S
    from autopilot.param_store import ALL_PARAMS

    from autopilot.mavlink_params import PARAM_LIST_PER_TICK

    v, sink, _ = _vehicle(tmp_path)
    for _ in range(50):
        v.handle(wire(GCS.param_request_list_encode(7, 1)), 0.0)
    n = len(ALL_PARAMS)
    assert v.counters["param_list_coalesced"] == 49
    t0 = time.monotonic()
    for k in range(1, n):  # ticks inside the interval: the one list, streamed a few values a tick
        v.params.poll(t0)
        assert len(sink.of("PARAM_VALUE")) == min(n, k * PARAM_LIST_PER_TICK), "never more than a tick's share"
    assert [m.param_index for m in sink.of("PARAM_VALUE")] == list(range(n)), "one whole list, the other 49 coalesced"
    v.params.poll(t0 + PARAM_LIST_MIN_INTERVAL_S)  # the deferred list starts, once
    for _ in range(n):
        v.params.poll(t0 + 5 * PARAM_LIST_MIN_INTERVAL_S)
    values = sink.of("PARAM_VALUE")
    assert len(values) == 2 * n and [m.param_index for m in values[n:]] == list(range(n))
