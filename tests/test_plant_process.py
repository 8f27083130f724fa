"""usv-plant as a real process: zenoh on loopback, scripted command publishers in their own
processes, MCAP read back."""

import math
import os
import signal
import time

import numpy as np
import pytest

from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, PlantTick, VesselState
from plantproc import free_port, read_mcap, start_plant, start_publisher, stop, zenoh_session
from sitl_plant.scenario import resolve
from sitl_plant.study.simulator import predict_open_loop

TAU = {2: (5e4, 1e6), 3: (3e4, -5e5)}


def _states(msgs, vid):
    out = [VesselState.FromString(d) for t, _, d in msgs if t == f"usv/{vid}/state"]
    return np.array([[s.x_n_m, s.y_e_m, s.psi_rad, s.u_ms, s.v_ms, s.r_rads] for s in out]), out


def _lockstep_run(tmp_path, name, duration_s, scenario="paper-line"):
    port = free_port()
    mcap = tmp_path / f"{name}.mcap"
    plant = start_plant(port, "--scenario", scenario, "--pacing", "lockstep", "--duration", str(duration_s),
                        "--mcap", str(mcap), "--wait-autopilots", "2", ready=False)
    pubs = [start_publisher(port, vid, "--lockstep", "--tau-u", str(tu), "--tau-r", str(tr)) for vid, (tu, tr) in TAU.items()]
    t0 = time.monotonic()
    _, err = plant.communicate(timeout=120)
    wall = time.monotonic() - t0
    for p in pubs:
        stop(p)
    assert plant.returncode == 0, err[-2000:]
    return mcap, wall, err


def test_state_topic_at_configured_rate(tmp_path):
    port = free_port()
    plant = start_plant(port, "--scenario", "paper-line")
    got = []
    s = zenoh_session(port)
    try:
        sub = s.declare_subscriber("usv/2/state", lambda smp: got.append((time.monotonic(), smp.payload.to_bytes())))
        time.sleep(0.5)
        got.clear()
        time.sleep(2.0)
        sub.undeclare()
    finally:
        s.close()
        rc, err = stop(plant, signal.SIGTERM)
    assert rc == 0, err  # SIGTERM is a clean stop too
    rate = (len(got) - 1) / (got[-1][0] - got[0][0])
    assert 45.0 <= rate <= 55.0, rate  # plant.state_rate_hz = 50 in paper-line
    st = [VesselState.FromString(b) for _, b in got]
    assert all(m.schema_version == SCHEMA_VERSION and m.vessel_id == 2 for m in st)
    assert np.all(np.diff([m.seq for m in st]) >= 1)
    assert abs(st[0].lat_deg - 59.437) < 0.01 and abs(st[0].lon_deg - 10.479) < 0.01


def test_lockstep_constant_commands_match_in_process_prediction(tmp_path):
    mcap, wall, _ = _lockstep_run(tmp_path, "a", 20.0)
    msgs, summary = read_mcap(mcap)
    assert summary is not None and summary.chunk_indexes
    scn = resolve("paper-line", "practical")
    pred = predict_open_loop(scn, TAU, 2000)
    for i, vid in enumerate((2, 3)):
        got, raw = _states(msgs, vid)
        ticks = np.array([m.tick for m in raw])
        assert ticks[0] == 0 and np.all(np.diff(ticks) == 1), "every physics tick is recorded"
        ref = pred[ticks, i, :].copy()
        diff = got - ref
        diff[:, 2] = np.remainder(diff[:, 2] + np.pi, 2 * np.pi) - np.pi  # the plant publishes psi wrapped
        scale = np.maximum(np.abs(ref), 1.0)
        rel = np.max(np.abs(diff) / scale)
        assert rel < 1e-6, (vid, rel)
        assert np.max(np.abs(got[:, :2] - got[0, :2])) > 10.0, "the hull actually moved"


def test_plant_applies_sea_loads_as_the_in_process_model(tmp_path):
    """Waves, wind and current in the plant process: same trajectory and loads as predicted."""
    from autopilot.msgs import EnvironmentLoads

    mcap, _, _ = _lockstep_run(tmp_path, "sea", 5.0, scenario="sea-state")
    msgs, _ = read_mcap(mcap)
    scn = resolve("sea-state")
    pred = predict_open_loop(scn, TAU, 500)
    got, raw = _states(msgs, 2)
    ticks = np.array([m.tick for m in raw])
    np.testing.assert_allclose(got[:, :2], pred[ticks, 0, :2], rtol=1e-9, atol=1e-9)
    loads = [EnvironmentLoads.FromString(d) for t, _, d in msgs if t == "usv/2/loads"]
    w = scn.loads()(0.0, pred[0])
    assert loads[0].d_v_n == pytest.approx(w[0, 1], rel=1e-12)
    assert np.std([m.d_u_n for m in loads]) > 1e3


def test_lockstep_60s_faster_than_real_time_and_bit_for_bit(tmp_path):
    a, wall_a, _ = _lockstep_run(tmp_path, "a", 60.0)
    b, wall_b, _ = _lockstep_run(tmp_path, "b", 60.0)
    assert wall_a < 60.0 and wall_b < 60.0, (wall_a, wall_b)
    ma, _ = read_mcap(a)
    mb, _ = read_mcap(b)
    # plant/tick carries wall-clock timing: everything else must be identical to the bit
    da = [m for m in ma if m[0] != "plant/tick"]
    db = [m for m in mb if m[0] != "plant/tick"]
    assert len(da) == len(db) > 6000 * 3
    assert da == db
    ticks = [PlantTick.FromString(d) for t, _, d in ma if t == "plant/tick"]
    assert ticks[-1].lockstep_timeouts == 0 and ticks[-1].commands_stale == 0


def test_kill9_publisher_zeroes_command_plant_unaffected_then_sigint_closes_mcap(tmp_path):
    port = free_port()
    mcap = tmp_path / "k.mcap"
    plant = start_plant(port, "--scenario", "paper-line", "--speedup", "2", "--mcap", str(mcap))
    pub = start_publisher(port, 2, "--tau-u", "5e4", "--tau-r", "1e6", "--rate-hz", "50")
    time.sleep(1.5)
    os.kill(pub.pid, signal.SIGKILL)
    pub.wait(10)
    time.sleep(1.5)
    assert plant.poll() is None, "plant survived the publisher's death"
    rc, err = stop(plant, signal.SIGINT)
    assert rc == 0, err[-2000:]
    assert "vessel 2: command older than 0.50 s, thrust and torque zeroed" in err
    msgs, summary = read_mcap(mcap)
    assert summary is not None and summary.statistics.message_count == len(msgs), "index written on SIGINT"
    applied = [ActuatorCommand.FromString(d) for t, _, d in msgs if t == "usv/2/cmd_applied"]
    taus = np.array([a.tau_u_n for a in applied])
    on = np.nonzero(taus == 5e4)[0]
    assert len(on) > 50, "commands were applied while the publisher lived"
    last_on = on[-1]
    assert np.all(taus[last_on + 1:] == 0.0) and len(taus) - last_on > 100, "zeroed after the kill and stayed zero"
    # zeroed within the timeout: the last accepted command's sim time + 0.5 s (+ one 50 Hz gap)
    stamps = [a.stamp_ns for a in applied]
    states = [VesselState.FromString(d) for t, _, d in msgs if t == "usv/2/state"]
    assert len(states) == len(applied)
    assert (stamps[last_on + 1] - stamps[last_on]) / 1e9 <= 0.5 + 0.02 + 0.01
    # and the plant went on stepping at its pace after the kill
    ticks = [PlantTick.FromString(d) for t, _, d in msgs if t == "plant/tick"]
    assert ticks[-1].tick - ticks[last_on].tick > 200
    assert np.percentile([t.lateness_ns for t in ticks], 99) < 20e6


def test_garbage_commands_counted_no_crash_pace_held(tmp_path):
    port = free_port()
    mcap = tmp_path / "g.mcap"
    plant = start_plant(port, "--scenario", "paper-line", "--mcap", str(mcap))
    s = zenoh_session(port)
    rng = np.random.default_rng(7)
    try:
        time.sleep(0.5)
        from autopilot.zenoh_link import payload_encoding

        typed = payload_encoding("ActuatorCommand")
        pub2 = s.declare_publisher("usv/2/cmd", encoding=typed)
        pub9 = s.declare_publisher("usv/9/cmd", encoding=typed)
        untyped = s.declare_publisher("usv/2/cmd")  # a good command without its typed envelope ...
        mistyped = s.declare_publisher("usv/2/cmd", encoding=payload_encoding("VesselState"))  # ... or another type
        good = dict(schema_version=SCHEMA_VERSION, vessel_id=2, tau_u_n=1e4, tau_r_nm=0.0)
        bad = {
            "parse": [bytes(rng.integers(0, 256, 40, dtype=np.uint8)) + b"\xff\xff\xff" for _ in range(20)],
            "non_finite": [ActuatorCommand(**{**good, "tau_u_n": math.nan}, seq=100 + i).SerializeToString() for i in range(5)]
                          + [ActuatorCommand(**{**good, "tau_r_nm": math.inf}, seq=200 + i).SerializeToString() for i in range(5)],
            "wrong_id": [ActuatorCommand(**{**good, "vessel_id": 3}, seq=300 + i).SerializeToString() for i in range(5)],
            "out_of_range": [ActuatorCommand(**{**good, "tau_u_n": 1e15}, seq=400 + i).SerializeToString() for i in range(5)],
            "schema_version": [ActuatorCommand(**{**good, "schema_version": 99}, seq=500 + i).SerializeToString() for i in range(5)],
        }
        for payloads in bad.values():
            for p in payloads:
                pub2.put(p)
                time.sleep(0.005)
        for i in range(3):
            untyped.put(ActuatorCommand(**{**good, "tau_u_n": 5e4}, seq=600 + i).SerializeToString())
            mistyped.put(ActuatorCommand(**{**good, "tau_u_n": 5e4}, seq=700 + i).SerializeToString())
        pub9.put(ActuatorCommand(**{**good, "vessel_id": 9}, seq=1).SerializeToString())
        pub2.put(ActuatorCommand(**good, seq=1000).SerializeToString())
        pub2.put(ActuatorCommand(**good, seq=999).SerializeToString())  # out of order
        time.sleep(1.0)
    finally:
        s.close()
    rc, err = stop(plant)
    assert rc == 0, err[-2000:]
    from mcap.reader import make_reader

    with open(mcap, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    counters = meta["counters"]
    for reason, payloads in bad.items():
        got = int(counters.get(f"rejected_{reason}", 0))
        if reason == "parse":
            assert got >= 1  # a random byte string may happen to parse as a (wrong) message
        else:
            assert got == len(payloads), (reason, got, counters)
    assert int(counters["rejected_unknown_vessel"]) == 1
    assert int(counters["rejected_out_of_order"]) == 1
    assert int(counters["rejected_wrong_type"]) == 6, "an untyped or mistyped sample is never decoded"
    assert "dropped command on usv/2/cmd: non_finite" in err
    msgs, _ = read_mcap(mcap)
    applied = [ActuatorCommand.FromString(d) for t, _, d in msgs if t == "usv/2/cmd_applied"]
    assert any(a.tau_u_n == 1e4 for a in applied), "the one good command was applied"
    assert all(math.isfinite(a.tau_u_n) and abs(a.tau_u_n) <= 1e4 for a in applied)
    ticks = [PlantTick.FromString(d) for t, _, d in msgs if t == "plant/tick"]
    assert np.percentile([t.lateness_ns for t in ticks], 99) < 20e6, "pace held"


def test_bad_scenario_exits_2():
    import subprocess

    from conftest import cli

    p = subprocess.run([cli("usv-plant"), "--scenario", "paper-line", "--set", "plant.cmd_timeout_s=-1"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2 and "plant.cmd_timeout_s" in p.stderr
