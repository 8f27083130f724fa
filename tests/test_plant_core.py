"""PlantCore without transport: validation reasons, hold, timeout, geodesy, messages."""

import math

import numpy as np
import pytest

from autopilot.geodesy import GeoOrigin
from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, CommandMode
from sitl_plant.process.core import PlantCore, PlantSettings
from sitl_plant.scenario import resolve
from sitl_plant.study.simulator import predict_open_loop


def core(**plant):
    scn = resolve("paper-line", "practical", [f"plant.{k}={v}" for k, v in plant.items()])
    return PlantCore(scn, PlantSettings.from_scenario(scn))


def cmd(**kw):
    base = dict(schema_version=SCHEMA_VERSION, vessel_id=2, seq=1, tau_u_n=1e4, tau_r_nm=2e5)
    base.update(kw)
    return ActuatorCommand(**base).SerializeToString()


@pytest.mark.parametrize("key, payload, reason", [
    (2, b"\x08\x96\x01\xff\xff\xff\xff", "parse"),
    (2, cmd(schema_version=2), "schema_version"),
    (2, cmd(vessel_id=3), "wrong_id"),
    (None, cmd(), "wrong_id"),
    (9, cmd(vessel_id=9), "unknown_vessel"),
    (2, cmd(tau_u_n=math.nan), "non_finite"),
    (2, cmd(tau_r_nm=-math.inf), "non_finite"),
    (2, cmd(tau_u_n=2e9), "out_of_range"),
])
def test_rejects_with_reason_and_holds_previous(key, payload, reason):
    c = core()
    assert c.submit(2, cmd(seq=1)) is None
    assert c.submit(key, payload) == reason
    assert c.rejected[reason] == 1
    np.testing.assert_array_equal(c.tau[0], [1e4, 2e5])  # the good command is still held


def test_out_of_order_and_stop_mode():
    c = core()
    assert c.submit(2, cmd(seq=5)) is None
    assert c.submit(2, cmd(seq=5, tau_u_n=9.0)) == "out_of_order"
    assert c.submit(2, cmd(seq=6, mode=CommandMode.COMMAND_MODE_STOP)) is None
    np.testing.assert_array_equal(c.tau[0], [0.0, 0.0])


def test_timeout_zeroes_once_and_counts():
    c = core(cmd_timeout_s=0.1)
    c.submit(2, cmd())
    zeroed = []
    for _ in range(30):  # 0.3 s at 100 Hz
        zeroed += c.apply_timeouts()
        c.step()
    assert zeroed == [2] and c.stale_events == 1
    assert np.all(c.tau[0] == 0.0) and c.stale[0] and c.stale[1]


def test_steps_match_open_loop_prediction_exactly():
    c = core(cmd_timeout_s=100)
    c.submit(2, cmd(tau_u_n=5e4, tau_r_nm=1e6))
    c.submit(3, cmd(vessel_id=3, tau_u_n=3e4, tau_r_nm=-5e5))
    for _ in range(300):
        c.step()
    pred = predict_open_loop(c.scn, {2: (5e4, 1e6), 3: (3e4, -5e5)}, 300)
    np.testing.assert_array_equal(c.x, pred[-1])


def test_steps_in_a_sea_match_open_loop_prediction_exactly():
    """Every load on (waves and gusts at their own rate, current, the paper's disturbance): the
    plant's step takes its first stage's loads from the ones it evaluated for its record, and
    still gives the bits of the open-loop prediction that evaluates them at every stage."""
    scn = resolve("sea-state", None, [])
    c = PlantCore(scn, PlantSettings.from_scenario(scn))
    taus = {f.vessel_id: (4e4 + 1e4 * i, (-1) ** i * 6e5) for i, f in enumerate(scn.followers)}
    c.tau[:] = [taus[f.vessel_id] for f in scn.followers]
    for _ in range(250):  # 2.5 s: knots of the 10 Hz load rate 25 times
        c.step()
    pred = predict_open_loop(c.scn, taus, 250)
    assert np.any(c.w != 0.0) and c.scn.loads().models  # the sea is really on
    np.testing.assert_array_equal(c.x, pred[-1])


def test_state_messages_carry_geodesy_and_kinematic_leader():
    c = core()
    msgs = c.state_messages()
    assert [m.vessel_id for m in msgs] == [1, 2, 3]
    assert msgs[0].kinematic and not msgs[1].kinematic
    lat, lon = c.settings.origin.to_geodetic(msgs[1].x_n_m, msgs[1].y_e_m)
    assert (msgs[1].lat_deg, msgs[1].lon_deg) == (lat, lon)
    assert all(m.seq == 1 for m in msgs)
    assert c.state_messages(publish=False)[0].seq == 1


def test_state_rate_must_divide_physics_rate():
    with pytest.raises(ValueError, match="state_rate_hz"):
        core(state_rate_hz=30)


def test_geodesy_round_trip_and_scale():
    o = GeoOrigin(59.437, 10.479)
    lat, lon = o.to_geodetic(1000.0, 0.0)
    assert abs((lat - 59.437) * 111_900 - 1000.0) < 5.0  # ~111.9 km per degree of latitude at 59.4 N
    lat, lon = o.to_geodetic(0.0, 1000.0)
    assert abs((lon - 10.479) * 111_320 * math.cos(math.radians(59.437)) - 1000.0) < 10.0
    for x, y in [(0, 0), (123.4, -567.8), (-2500.0, 2500.0)]:
        xx, yy = o.to_local(*o.to_geodetic(x, y))
        assert abs(xx - x) < 1e-6 and abs(yy - y) < 1e-6
    with pytest.raises(ValueError):
        GeoOrigin(95.0, 0.0)


def test_neither_a_forged_seq_nor_a_restarted_autopilot_locks_a_vessel_out():
    """Order is checked within one sender epoch while the command is live: a restart (new epoch)
    is taken at once; a forged seq = 2**64 - 1 in the live epoch costs at most cmd_timeout_s."""
    c = core(cmd_timeout_s=0.1)
    a, b = 0x1234_5678_9ABC_DEF1, 0x0FED_CBA9_8765_4321
    for k in range(1, 51):
        assert c.submit(2, cmd(seq=k, epoch=a)) is None
    assert c.submit(2, cmd(seq=1, epoch=b, tau_u_n=7.0)) is None, "a restarted autopilot: taken at once"
    assert c.tau[0, 0] == 7.0 and c.new_epochs == 2  # (the first command was a new epoch too)
    assert c.submit(2, cmd(seq=1, epoch=b)) == "out_of_order", "order still holds within the epoch"
    assert c.submit(2, cmd(seq=2**64 - 1, epoch=b, tau_u_n=-1.0)) is None  # forged, in the live epoch
    assert c.submit(2, cmd(seq=2, epoch=b)) == "out_of_order"
    ticks = 0
    while c.submit(2, cmd(seq=3 + ticks, epoch=b, tau_u_n=8.0)) is not None:
        c.apply_timeouts()
        c.step()
        ticks += 1
    assert ticks * c.h_s <= 0.1 + 2 * c.h_s, "locked out no longer than cmd_timeout_s"
    assert c.tau[0, 0] == 8.0
    assert c.submit(2, cmd(seq=2**64 - 1, epoch=0xBAD, tau_u_n=-1.0)) is None  # forged, another epoch
    assert c.submit(2, cmd(seq=4 + ticks, epoch=b, tau_u_n=9.0)) is None and c.tau[0, 0] == 9.0, "no lockout at all"


def test_messages_are_the_plants_own_refilled_with_every_field_each_tick():
    """One message of each kind per vessel, refilled every tick (plant_messages.py): the same
    objects tick after tick, each equal to a message built anew from that tick's numbers, so a
    field set at one tick (a FORMATION mode, a thrust) never survives into the next (STOP, 0)."""
    from autopilot.msgs import EnvironmentLoads, VesselState

    def fresh(c):
        out = []
        for vid, xs, (tu, tr), w, i in zip(c.ids, c.x.tolist(), c.tau.tolist(), c.w.tolist(), range(len(c.ids))):
            lat, lon = c.settings.origin.to_geodetic(xs[0], xs[1])
            out.append((
                VesselState(schema_version=SCHEMA_VERSION, vessel_id=vid, stamp_ns=c.t_ns, seq=c.seq, tick=c.tick,
                            x_n_m=xs[0], y_e_m=xs[1], psi_rad=math.remainder(xs[2], 2 * math.pi), u_ms=xs[3],
                            v_ms=xs[4], r_rads=xs[5], lat_deg=lat, lon_deg=lon),
                ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=vid, stamp_ns=c.t_ns, seq=max(c.cmd_seq[i], 0),
                                state_tick=max(c.cmd_state_tick[i], 0), tau_u_n=tu, tau_r_nm=tr,
                                mode=CommandMode.COMMAND_MODE_STOP if c.stale[i] else CommandMode.COMMAND_MODE_FORMATION),
                EnvironmentLoads(schema_version=SCHEMA_VERSION, vessel_id=vid, stamp_ns=c.t_ns, d_u_n=w[0], d_v_n=w[1],
                                 d_r_nm=w[2])))
        return out

    c = core(cmd_timeout_s=0.05)
    ids_first = None
    seen_modes = set()
    for k in range(12):  # vessel 2 commanded at tick 1, stale (timed out) from tick 7; vessel 3 never
        if k == 1:
            c.submit(2, cmd(seq=1, tau_u_n=5e4, tau_r_nm=1e6, state_tick=7))
        c.apply_timeouts()
        got = list(zip(c.state_messages()[1:], c.applied_messages(), c.load_messages()))
        ids_now = [id(m) for row in got for m in row]
        ids_first = ids_first or ids_now
        assert ids_now == ids_first, "the same message objects every tick"
        assert got == fresh(c), f"tick {k}: a refilled message differs from one built anew"
        seen_modes.add(got[0][1].mode)
        c.step()
    assert seen_modes == {CommandMode.COMMAND_MODE_STOP, CommandMode.COMMAND_MODE_FORMATION}
    assert c.stale_events == 1 and got[0][1].tau_u_n == 0.0
