"""Benchmark of one autopilot loop tick in-process: what it costs beyond the control law.

A real ``AutopilotProcess`` (follower, lockstep, practical preset, a real MCAP, a real zenoh
session connected to a peer in this process, MAVLink over UDP to a port nobody reads) is fed one
own state per tick through its zenoh callback and the leader's GLOBAL_POSITION_INT + ATTITUDE +
SYSTEM_TIME through its MAVLink handler, as the plant and the relay would. Per tick:

- ``overhead``: own-state decode + the loop's ``_step`` (leader input, role, command and status
  build + encode, zenoh publish, MCAP record, MAVLink telemetry) minus the controller update;
- ``control``: the controller update inside that tick (the baseline: the law itself);
- ``leader_rx``: parsing the leader's three MAVLink frames and handing them to the loop (the
  reader thread's share per tick).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/: shared helpers
from plantproc import free_port  # noqa: E402
from swarmproc import write_vessel_config  # noqa: E402

ORIGIN = (59.4370, 10.4790)  # write_vessel_config's geodetic origin


class _TimedController:
    """The loop's controller with its update timed (the law's share of a tick)."""

    def __init__(self, inner) -> None:
        self.inner, self.last_ns = inner, 0

    def update(self, *args):
        t0 = time.perf_counter_ns()
        out = self.inner.update(*args)
        self.last_ns = time.perf_counter_ns() - t0
        return out


def _leader_frames(k: int, dt: float):
    """The relay's frames for tick k as bytes: GLOBAL_POSITION_INT, ATTITUDE, SYSTEM_TIME."""
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.geodesy import GeoOrigin

    enc = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    t_ms = int(round(k * dt * 1e3))
    lat, lon = GeoOrigin(*ORIGIN).to_geodetic(0.0, 2.0 * k * dt)
    return b"".join([
        enc.global_position_int_encode(t_ms, int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0, 0, 200, 0, 9000)
        .pack(enc),
        enc.attitude_encode(t_ms, 0.0, 0.0, 1.5708, 0.0, 0.0, 0.0).pack(enc),
        enc.system_time_encode(0, t_ms).pack(enc)])


def _own_payload(k: int, dt: float) -> bytes:
    from autopilot.geodesy import GeoOrigin
    from autopilot.msgs import SCHEMA_VERSION, VesselState

    x, y = -5.0, 2.0 * k * dt
    lat, lon = GeoOrigin(*ORIGIN).to_geodetic(x, y)
    return VesselState(schema_version=SCHEMA_VERSION, vessel_id=2, stamp_ns=int(round(k * dt * 1e9)), seq=k, tick=2 * k,
                       x_n_m=x, y_e_m=y, psi_rad=1.5708, u_ms=2.0, v_ms=0.0, r_rads=0.0, lat_deg=lat,
                       lon_deg=lon).SerializeToString()


def measure(ticks: int) -> dict[str, list[float]]:
    """Per-tick samples in us: overhead, control, leader_rx (the first 10 % dropped: warm-up)."""
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.config import load
    from autopilot.pacing import Tick
    from autopilot.process import AutopilotProcess
    from autopilot.zenoh_link import open_session

    dt = 0.02
    out = {"overhead": [], "control": [], "leader_rx": []}
    with tempfile.TemporaryDirectory() as d:
        zport = free_port()
        peer = open_session([f"tcp/127.0.0.1:{zport}"])
        cfg_path = write_vessel_config(Path(d) / "v2.toml", 2, "follower", [f"udpout:127.0.0.1:{free_port()}"], zport,
                                       "lockstep", Path(d), {"FORM_DIST_M": 5.0, "FORM_ANG_DEG": 90.0})
        proc = AutopilotProcess(load(cfg_path))
        timed = proc.ctrl = _TimedController(proc.ctrl)
        rx = mavlink.MAVLink(None)
        rx.robust_parsing = True
        frames = [_leader_frames(k, dt) for k in range(ticks)]
        payloads = [_own_payload(k, dt) for k in range(ticks)]
        try:
            for k in range(ticks):
                t0 = time.perf_counter_ns()
                for m in rx.parse_buffer(frames[k - 1] if k else frames[0]) or []:
                    proc._on_mavlink(m)
                t1 = time.perf_counter_ns()
                timed.last_ns = 0
                proc.own_input.on_payload(payloads[k])
                proc._step(Tick(2 * k, int(round(k * dt * 1e9)), 0))
                t2 = time.perf_counter_ns()
                if k >= ticks // 10:
                    out["leader_rx"].append((t1 - t0) / 1e3)
                    out["overhead"].append((t2 - t1 - timed.last_ns) / 1e3)
                    out["control"].append(timed.last_ns / 1e3)
            assert proc.rec.messages >= 4 * (ticks - 1), "every tick recorded (status, cmd, state_in, target)"
            assert proc.vehicle.armed, "the follower armed and flew"
        finally:
            proc.close()
            peer.close()
    return out
