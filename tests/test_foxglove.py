"""The viewer channels in Foxglove's published schemas (autopilot/viz.py): the builders' frames
and units, the MCAP read back as Foxglove reads it (mcap-protobuf-support's DecoderFactory, the
schema embedded in the file), and the live view (usv-swarm --foxglove) with a real WebSocket
client speaking the Foxglove WebSocket protocol (subprotocol foxglove.sdk.v1: the SDK's name for
what was foxglove.websocket.v1, the same messages; the SDK refuses the old name)."""

import asyncio
import json
import math
import os
import struct
import subprocess
import sys
import time

import pytest

from conftest import ROOT, cli
from plantproc import free_port, tcp_base_port

FOXGLOVE_SCHEMAS = {"fix": "foxglove.LocationFix", "tf": "foxglove.FrameTransforms", "scene": "foxglove.SceneUpdate",
                    "log": "foxglove.Log"}


def test_builders_frames_units_and_rate():
    from foxglove_schemas_protobuf.Log_pb2 import Log

    from autopilot.viz import MAP_FRAME, VIZ_PERIOD_NS, VesselViz

    viz = VesselViz(2, cp_offset_m=10.0)
    # heading north (psi 0), 2 m/s surge, 1 m/s sway (to starboard = east) at x_n 30, y_e -4
    fix, tf = viz.pose(1_500_000_000, 59.4, 10.5, 30.0, -4.0, 0.0, 2.0, 1.0)
    assert (fix.latitude, fix.longitude, fix.heading) == (59.4, 10.5, 0.0)
    assert (fix.velocity.x, fix.velocity.y) == pytest.approx((1.0, 2.0), abs=1e-12)  # ENU: east, north
    assert (fix.timestamp.seconds, fix.timestamp.nanos) == (1, 500_000_000)
    t = tf.transforms[0]
    assert (t.parent_frame_id, t.child_frame_id) == (MAP_FRAME, "usv_2")
    assert (t.translation.x, t.translation.y) == (-4.0, 30.0)
    yaw = 2 * math.atan2(t.rotation.z, t.rotation.w)
    assert yaw == pytest.approx(math.pi / 2, abs=1e-12)  # north is +90 deg from ENU's x (east)
    _, tf = viz.pose(0, 0, 0, 0, 0, math.pi / 2, 0, 0)  # heading east
    assert 2 * math.atan2(tf.transforms[0].rotation.z, tf.transforms[0].rotation.w) == pytest.approx(0, abs=1e-12)
    scene = viz.setpoint(7, (5.0, 6.0))
    slot = scene.entities[1]
    assert slot.frame_id == MAP_FRAME and (slot.spheres[0].pose.position.x, slot.spheres[0].pose.position.y) == (6.0, 5.0)
    assert scene.entities[0].frame_locked and scene.entities[0].spheres[0].pose.position.x == 10.0
    assert len(viz.setpoint(8, None).entities) == 1 and viz.setpoint(8, None).deletions[0].id == "usv_2/slot"
    assert viz.log(3, 2, "FAILSAFE leader lost: HOLD").level == Log.FATAL  # MAV_SEVERITY_CRITICAL
    assert viz.log(3, 4, "x").level == Log.WARNING and viz.log(3, 6, "mode HOLD").level == Log.INFO
    # 10 Hz of sim time from a 50 Hz loop: ticks at 0, 20, ... ms -> every fifth one
    due = [k for k in range(50) if viz.due(k * 20_000_000)]
    assert due == list(range(0, 50, 5)) and VIZ_PERIOD_NS == 100_000_000
    assert viz.due(0), "a clock that went back (a new run) is due at once"


def _decoded(path):
    """topic -> [(schema name, log_time, publish_time, decoded message)], decoded as Foxglove does."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    out = {}
    with open(path, "rb") as f:
        for schema, channel, message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            out.setdefault(channel.topic, []).append((schema.name, message.log_time, message.publish_time, decoded))
    return out


async def _foxglove_client(port: int, gcs_mode, want_log: str, timeout_s: float = 40.0):
    """Connect, subscribe to every advertised channel, and collect (topic, log_time, payload)
    until a Log message with ``want_log`` arrived (``gcs_mode()`` is called after the first fix)."""
    import websockets
    from foxglove_schemas_protobuf.Log_pb2 import Log

    got, channels = [], {}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"]) as ws:
        assert ws.subprotocol == "foxglove.sdk.v1"
        end, asked = time.monotonic() + timeout_s, False
        while time.monotonic() < end:
            frame = await asyncio.wait_for(ws.recv(), timeout=end - time.monotonic())
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "advertise":
                    new = {c["id"]: c for c in msg["channels"] if c["id"] not in channels}
                    channels.update(new)
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                        {"id": cid, "channelId": cid} for cid in new]}))
                continue
            assert frame[0] == 0x01, frame[:1]  # MessageData: sub id u32, log time u64, payload
            sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
            ch = channels[sub_id]
            got.append((ch["topic"], ch["schemaName"], log_time, bytes(frame[13:])))
            if ch["topic"].endswith("/fix") and not asked:
                asked = True
                await asyncio.to_thread(gcs_mode)
            if ch["topic"].endswith("/log") and want_log in Log.FromString(frame[13:]).message:
                break
    return channels, got


@pytest.mark.timeout(300)
def test_live_view_and_foxglove_channels_in_the_mcap(tmp_path):
    """A real-time swarm with --foxglove: a WebSocket client sees every vessel's four channels
    advertised in Foxglove's schemas and receives fixes and the Log of a mode change the GCS
    made; afterwards every autopilot's MCAP decodes with the protobuf decoder Foxglove uses, the
    fixes are the own states' positions, the transforms their ENU pose, the scene the slot."""
    from foxglove_schemas_protobuf.LocationFix_pb2 import LocationFix

    gport, fport, log = free_port(), free_port(), tmp_path / "run"
    sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--log-dir", str(log), "--gcs-port", str(gport),
                           "--zenoh-port", str(free_port()),
                           "--tcp-port", str(tcp_base_port()), "--peer-base-port", str(23000 + (os.getpid() % 500) * 40),
                           "--speedup", "2", "--duration", "50", "--foxglove", str(fport)],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        end = time.monotonic() + 90
        while time.monotonic() < end and not sw.stdout.readline().startswith("ready"):
            assert sw.poll() is None, sw.stderr.read()

        def hold():
            r = subprocess.run([cli("usv-gcs"), "--port", str(gport), "mode", "HOLD", "--sysid", "2"],
                               capture_output=True, text=True, timeout=30)
            assert r.returncode == 0, r.stderr

        channels, got = asyncio.run(_foxglove_client(fport, hold, "mode HOLD"))
        out, err = sw.communicate(timeout=120)
    finally:
        if sw.poll() is None:
            os.killpg(sw.pid, 2)
            sw.communicate(timeout=60)
    assert sw.returncode == 0, err[-3000:]
    advertised = {c["topic"]: c for c in channels.values()}
    for vid in (1, 2, 3):
        for suffix, schema in FOXGLOVE_SCHEMAS.items():
            c = advertised[f"usv/{vid}/{suffix}"]
            assert (c["encoding"], c["schemaName"], c["schemaEncoding"]) == ("protobuf", schema, "protobuf")
    fixes = [LocationFix.FromString(p) for t, _, _, p in got if t == "usv/2/fix"]
    assert len(fixes) >= 3 and all(abs(f.latitude - 59.437) < 0.01 and abs(f.longitude - 10.479) < 0.02 for f in fixes)
    assert any(t == "usv/2/log" for t, *_ in got)
    wall = [lt for *_, lt, _ in got]
    assert all(abs(lt - time.time_ns()) < 300e9 for lt in wall), "live log_time is the wall clock"
    _check_mcap(log / "autopilot-2.mcap", 2, want_log="mode HOLD")
    _check_mcap(log / "autopilot-1.mcap", 1)
    _check_plant_mcap(log / "plant.mcap", (1, 2, 3))


def _check_plant_mcap(path, vids) -> None:
    """The plant's truth: every vessel's fix and transform are its recorded state at 10 Hz."""
    d = _decoded(path)
    for vid in vids:
        states = {pt: m for _, _, pt, m in d[f"usv/{vid}/state"]}
        fixes, tfs = d[f"plant/usv/{vid}/fix"], d[f"plant/usv/{vid}/tf"]
        assert {r[0] for r in fixes} == {"foxglove.LocationFix"} and len(fixes) == len(tfs) == len(d[f"plant/usv/{vid}/scene"])
        assert abs(len(fixes) - (fixes[-1][2] - fixes[0][2]) / 1e8 - 1) < 1, "10 Hz of sim time"
        for (_, _, pt, fix), (_, _, _, tf) in zip(fixes, tfs):
            st = states[pt]
            assert (fix.latitude, fix.longitude, fix.heading) == (st.lat_deg, st.lon_deg, st.psi_rad)
            t = tf.transforms[0]
            assert t.child_frame_id == f"usv_{vid}_truth" and (t.translation.x, t.translation.y) == (st.y_e_m, st.x_n_m)


def _check_mcap(path, vid: int, want_log: str | None = None) -> None:
    d = _decoded(path)
    for suffix, schema in FOXGLOVE_SCHEMAS.items():
        if suffix == "log" and want_log is None:
            continue  # the relay (always armed, always AUTO) may have said nothing
        rows = d[f"usv/{vid}/{suffix}"]
        assert rows and all(r[0] == schema for r in rows), (suffix, rows[:1])
    states = {pt: m for _, _, pt, m in d[f"usv/{vid}/state_in"]}
    assert next(iter(states.values())).DESCRIPTOR.full_name == "usv.v1.VesselState", "the project's channels decode too"
    fixes = d[f"usv/{vid}/fix"]
    # 10 Hz of sim time: the first tick of every 100 ms the loop ran in, and only that one
    buckets = [pt // 100_000_000 for _, _, pt, _ in fixes]
    assert len(set(buckets)) == len(buckets) == len({pt // 100_000_000 for pt in states}), "one fix per 100 ms"
    rate_hz = (len(buckets) - 1) / ((fixes[-1][2] - fixes[0][2]) * 1e-9)
    assert 8.0 < rate_hz < 10.5, rate_hz  # below 10 Hz only where the loop missed a whole 100 ms
    for (_, log_time, pt, fix), (_, _, _, tf) in zip(fixes, d[f"usv/{vid}/tf"]):
        st = states[pt]  # the own state of that tick: same position, heading, time
        assert (fix.latitude, fix.longitude, fix.heading) == (st.lat_deg, st.lon_deg, st.psi_rad)
        assert fix.timestamp.seconds * 1_000_000_000 + fix.timestamp.nanos == pt == st.stamp_ns
        t = tf.transforms[0]
        assert (t.translation.x, t.translation.y) == (st.y_e_m, st.x_n_m)
        assert abs(log_time - pt) > 1e15, "log_time is the wall clock (since 1970), not sim time"
    if vid != 1:
        _, _, pt, scene = d[f"usv/{vid}/scene"][-1]
        slot = scene.entities[1].spheres[0].pose.position
        own = states[pt]
        cp_offset = scene.entities[0].spheres[0].pose.position.x
        cp_e, cp_n = own.y_e_m + cp_offset * math.sin(own.psi_rad), own.x_n_m + cp_offset * math.cos(own.psi_rad)
        assert math.hypot(slot.x - cp_e, slot.y - cp_n) < 5.0, "the slot is near the control point (settled)"
    if want_log:
        texts = [(m.level, m.message) for *_, m in d[f"usv/{vid}/log"]]
        assert (2, want_log) in texts, texts  # INFO
        assert any(m == "armed" for _, m in texts), texts


def test_live_view_without_the_extra_is_one_line_and_exit_2(tmp_path):
    """No foxglove-sdk installed (simulated: the module blocked): one line, exit 2, nothing started."""
    code = ("import sys; sys.modules['foxglove'] = None\n"
            "from gcs_tools.swarm import main\n"
            f"sys.exit(main(['--foxglove', '--log-dir', {str(tmp_path / 'run')!r}, '--zenoh-port', '{free_port()}']))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True,
                       text=True, timeout=60, cwd=ROOT)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().splitlines() == [
        "usv-swarm: error: this needs foxglove, from the foxglove extra: deploy/bootstrap.sh foxglove"], r.stderr
    assert not list((tmp_path / "run").glob("*.toml")), "nothing written before the check"


def test_statustexts_of_other_threads_are_logged_in_the_tick_after_them():
    """The loop's own texts in their tick; a reader thread's in the tick that starts after it,
    never mid-tick (a lockstep run's log stays deterministic); other messages pass untouched."""
    import threading

    from pymavlink.dialects.v20 import common as mav

    from autopilot.viz import ViewerFeed

    enc, sent, written = mav.MAVLink(None, srcSystem=2, srcComponent=1), [], []
    feed = ViewerFeed(2, 0.0, lambda topic, msg, sim_ns, wall_ns, data: written.append((topic, sim_ns, msg.message)))
    send = feed.tap(sent.append)

    def from_reader(text):
        t = threading.Thread(target=send, args=(enc.statustext_encode(mav.MAV_SEVERITY_INFO, text.encode()),))
        t.start()
        t.join()

    from_reader("mode HOLD")  # before the first tick
    feed.start_tick()
    send(enc.statustext_encode(mav.MAV_SEVERITY_CRITICAL, b"FAILSAFE leader lost: HOLD"))  # the loop's own
    from_reader("PARAM_SET refused")  # a reader thread, mid-tick
    send(enc.heartbeat_encode(10, 3, 0, 0, 0))
    feed.record(20, 0, None, None)
    feed.start_tick()
    feed.record(40, 0, None, None)
    assert written == [("usv/2/log", 20, "mode HOLD"), ("usv/2/log", 20, "FAILSAFE leader lost: HOLD"),
                       ("usv/2/log", 40, "PARAM_SET refused")]
    assert len(sent) == 4, "every message still goes out"
