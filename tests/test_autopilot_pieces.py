"""Onboard building blocks of the autopilot process: loop timing, leader tracking, parameters."""

import json
import math

import pytest

from autopilot.control.params import ParamError
from autopilot.geodesy import GeoOrigin
from autopilot.leader_tracker import HDG_UNKNOWN, LeaderTracker
from autopilot.loop import FixedRateLoop
from autopilot.param_store import (
    ALL_PARAMS,
    MAV_PARAM_TYPE_INT32,
    MAV_PARAM_TYPE_REAL32,
    LeaderLostAction,
    ParamEncoding,
    ParamStore,
    decode,
    encode,
    mav_type,
)
from autopilot.paths import Circle


class FakeClock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t

    def sleep(self, dt):
        assert dt >= 0
        self.t += dt


# --- loop -------------------------------------------------------------------------------
def test_deadlines_are_absolute_no_drift():
    c = FakeClock()
    loop = FixedRateLoop(50.0, c, c.sleep)
    starts = []
    for k in range(1000):
        tt = loop.wait_next()
        starts.append(tt.deadline_s)
        c.t += 0.0137  # work shorter than the period
    assert starts[-1] == pytest.approx(100.0 + 999 * 0.02, abs=1e-9)
    assert loop.overruns == 0


def test_overrun_counted_and_skipped_not_bunched():
    c = FakeClock()
    loop = FixedRateLoop(10.0, c, c.sleep)  # T = 0.1 s
    t0 = loop.wait_next()
    assert t0.tick == 0
    c.t += 0.35  # overran ticks 1, 2, 3
    t = loop.wait_next()
    assert (t.tick, t.skipped) == (4, 3) and t.deadline_s == pytest.approx(100.4)
    assert c.t == pytest.approx(100.4)  # slept to the next future deadline, no burst
    c.t += 0.01
    t = loop.wait_next()
    assert (t.tick, t.skipped) == (5, 0) and loop.overruns == 1 and loop.skipped_total == 3


def test_late_but_within_period_is_lateness_not_overrun():
    c = FakeClock()
    loop = FixedRateLoop(10.0, c, c.sleep)
    loop.wait_next()
    c.t += 0.15  # past deadline 1 by 0.05 s but before deadline 2
    t = loop.wait_next()
    assert t.tick == 1 and t.lateness_s == pytest.approx(0.05) and loop.overruns == 0


# --- leader -----------------------------------------------------------------------------
ORIGIN = GeoOrigin(59.437, 10.479)


def _gpi(tracker, t, x, y, psi, speed, hdg_known=True):
    lat, lon = ORIGIN.to_geodetic(x, y)
    vn, ve = speed * math.cos(psi), speed * math.sin(psi)
    hdg = round(math.degrees(psi) % 360 * 100) % 36000 if hdg_known else HDG_UNKNOWN
    return tracker.on_global_position_int(t, round(lat * 1e7), round(lon * 1e7), round(vn * 100), round(ve * 100), hdg)


def test_extrapolates_a_circle_between_5hz_messages():
    path = Circle(0.0, 0.0, 0.3, 2.0, 30.0, 1)
    tr = LeaderTracker(ORIGIN, timeout_s=1.0, max_extrapolation_s=0.5)
    worst = 0.0
    for k in range(50):  # 5 Hz for 10 s
        t = 0.2 * k
        x, y, psi, u, v, r = path.state(t)
        _gpi(tr, t, x, y, psi, u)
        tr.on_attitude(t, r)
        for j in range(1, 10):  # 50 Hz loop in between
            tq = t + 0.02 * j
            if j * 0.02 >= 0.2:
                break
            est = tr.estimate(tq)
            ex = path.state(tq)
            worst = max(worst, math.hypot(est.x_m - ex[0], est.y_m - ex[1]))
            assert abs(math.remainder(est.psi_rad - ex[2], 2 * math.pi)) < 2e-3
    assert worst < 0.02, worst  # degE7 and cm/s quantisation, not the model


def test_yaw_rate_from_heading_changes_without_attitude():
    path = Circle(0.0, 0.0, 0.0, 2.0, 20.0, -1)  # r = -0.1 rad/s
    tr = LeaderTracker(ORIGIN, r_filter_tau_s=0.2)
    for k in range(40):
        t = 0.1 * k
        x, y, psi, *_ = path.state(t)
        _gpi(tr, t, x, y, psi, 2.0)
    assert tr.yaw_rate(4.0) == pytest.approx(-0.1, rel=0.02)


def test_stale_leader_is_nothing_and_bad_fields_are_counted():
    tr = LeaderTracker(ORIGIN, timeout_s=1.0)
    assert tr.estimate(0.0) is None
    _gpi(tr, 0.0, 10.0, 20.0, 1.0, 1.5)
    assert tr.estimate(0.99) is not None and tr.estimate(1.01) is None
    assert tr.age_s(1.5) == pytest.approx(1.5)
    assert not tr.on_global_position_int(2.0, 91 * 10**7, 0, 0, 0, 0)
    assert not tr.on_global_position_int(2.0, 0, 0, 0, 0, 36000)
    assert not tr.on_attitude(2.0, math.nan)
    assert tr.rejected == 3
    assert tr.fix.rx_time_s == 0.0  # bad messages did not replace the good one


def test_course_over_ground_when_heading_unknown():
    tr = LeaderTracker(ORIGIN)
    _gpi(tr, 0.0, 0.0, 0.0, -2.0, 3.0, hdg_known=False)
    st = tr.estimate(0.0)
    assert st.psi_rad == pytest.approx(-2.0, abs=1e-3) and st.u_ms == pytest.approx(3.0, abs=0.01)
    assert abs(st.v_ms) < 0.01


# --- parameters -------------------------------------------------------------------------
@pytest.mark.parametrize("encoding", list(ParamEncoding))
@pytest.mark.parametrize("value", [0, 1, 2, -1, 255, 123456789])
def test_int_encoding_round_trips(encoding, value):
    spec = ParamStore.spec("VL_SIGN") if -1 <= value <= 1 else ParamStore.spec("FOLL_SYSID")
    f = encode(spec, value, encoding)
    back = decode(spec, struct_f32(f), MAV_PARAM_TYPE_INT32, encoding)
    if encoding is ParamEncoding.C_CAST and abs(value) > 2**24:
        assert back != value  # C_CAST is exact only up to 2**24: why every int row here is small
    else:
        assert back == value


def struct_f32(x):
    import struct

    return struct.unpack("<f", struct.pack("<f", x))[0]


def test_bytewise_and_cast_differ_and_types_are_declared():
    spec = ParamStore.spec("FOLL_SYSID")
    assert encode(spec, 3, ParamEncoding.C_CAST) == 3.0
    assert encode(spec, 3, ParamEncoding.BYTEWISE) != 3.0  # the bytes of int 3 as a float32: a denormal
    assert mav_type(spec) == MAV_PARAM_TYPE_INT32 and mav_type(ParamStore.spec("K1")) == MAV_PARAM_TYPE_REAL32
    with pytest.raises(ParamError, match="FOLL_SYSID"):
        decode(spec, 2.5, MAV_PARAM_TYPE_INT32, ParamEncoding.C_CAST)
    with pytest.raises(ParamError, match="K1"):
        decode(ParamStore.spec("K1"), 1.0, MAV_PARAM_TYPE_INT32, ParamEncoding.C_CAST)


def test_store_validates_persists_atomically_and_survives_restart(tmp_path):
    path = tmp_path / "params.json"
    s = ParamStore(path)
    assert len(s) == len(ALL_PARAMS) and s.get("FORM_DIST_M") == 5.0
    assert s.set("FORM_DIST_M", 8.25) == 8.25
    assert s.set("FS_LEAD_ACT", 1) == LeaderLostAction.STOP
    s.set("K1", 0.1)  # float32-rounded like MAVLink shows it
    assert s.get("TAU_U_MAX_N") == 2e5  # the autopilot flies the practical preset by default
    s.set("TAU_U_MAX_N", math.inf)
    for bad, val in (("FORM_DIST_M", math.nan), ("FORM_DIST_M", -1.0), ("FS_LEAD_ACT", 7), ("NOPE", 1.0)):
        with pytest.raises(ParamError):
            s.set(bad, val)
    assert s.get("FORM_DIST_M") == 8.25  # a refused value changes nothing
    assert [p.name for p in tmp_path.iterdir()] == ["params.json"], "no temp files left behind"
    s2 = ParamStore(path)
    assert s2.get("FORM_DIST_M") == 8.25 and s2.get("FS_LEAD_ACT") == LeaderLostAction.STOP
    assert s2.get("K1") == struct_f32(0.1)
    assert math.isinf(s2.get("TAU_U_MAX_N"))  # inf survives JSON
    assert s2.controller_params().k1 == struct_f32(0.1)


def test_corrupt_or_bad_file_keeps_defaults_with_messages(tmp_path):
    path = tmp_path / "params.json"
    path.write_text("{not json")
    s = ParamStore(path)
    assert s.get("FORM_DIST_M") == 5.0 and "unreadable" in s.load_errors[0]
    path.write_text(json.dumps({"FORM_DIST_M": -5, "K2": 2.0, "BOGUS": 1}))
    s = ParamStore(path)
    assert s.get("K2") == 2.0 and s.get("FORM_DIST_M") == 5.0
    assert any("FORM_DIST_M" in e for e in s.load_errors) and any("BOGUS" in e for e in s.load_errors)


def test_extrapolation_past_the_horizon_keeps_the_leader_moving():
    """A Gilbert-Elliott burst longer than LEAD_EXTRAP_S: the estimate dead-reckons on
    (LEAD_FADE_S = inf) instead of freezing at the horizon while reporting the leader's speed
    (which left the slot 2 m/s x the overrun behind: the link-gnss failures); a finite fade
    slows it along the same arc with a velocity that matches its motion; 0 stops it there."""
    path = Circle(0.0, 0.0, 0.3, 2.0, 30.0, 1)
    x, y, psi, u, v, r = path.state(0.0)
    tr = LeaderTracker(ORIGIN, timeout_s=math.inf, max_extrapolation_s=3.0)
    _gpi(tr, 0.0, x, y, psi, u)
    tr.on_attitude(0.0, r)
    tr.attitude_timeout_s = math.inf
    est, ex = tr.estimate(5.5), path.state(5.5)  # 10 messages lost at 2 Hz
    assert math.hypot(est.x_m - ex[0], est.y_m - ex[1]) < 0.05
    assert (est.u_ms, est.r_rads) == pytest.approx((u, r), abs=0.01)
    tr.fade_s = 2.0
    a, b = tr.estimate(5.5), tr.estimate(5.5 + 1e-4)
    speed = math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) / 1e-4
    assert speed == pytest.approx(a.u_ms, rel=1e-3) and a.u_ms == pytest.approx(tr.fix.u_ms * math.exp(-2.5 / 2.0), rel=1e-12)
    at3 = path.state(3.0 + 2.0 * (1.0 - math.exp(-1.25)))  # the same arc, 3 s + T(1 - e^(-s/T)) along it
    assert math.hypot(a.x_m - at3[0], a.y_m - at3[1]) < 0.05
    tr.fade_s = 0.0
    h, late = tr.estimate(3.0), tr.estimate(9.0)
    assert (late.x_m, late.y_m) == pytest.approx((h.x_m, h.y_m)) and late.u_ms == late.r_rads == 0.0
