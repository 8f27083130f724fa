"""Benchmark of one autopilot loop tick in-process: what it costs beyond the control law.

A real ``AutopilotProcess`` (follower, lockstep, practical preset, a real MCAP, a real zenoh
session connected to a peer in this process, MAVLink over UDP to a port nobody reads) is fed one
own state per tick through its zenoh callback and the leader's SYSTEM_TIME (every tick) and
GLOBAL_POSITION_INT + ATTITUDE (their 10 Hz stream rate) through its MAVLink handler, as the plant
and the relay would. Per tick:

- ``overhead``: own-state decode + the loop's ``_tick`` (leader input, role, command and status
  build + encode, zenoh publish, MCAP record, MAVLink telemetry held and sent as one datagram, as
  the loop runs it) minus the controller update;
- ``control``: the controller update inside that tick (the baseline: the law itself);
- ``leader_rx``: parsing the leader's three MAVLink frames and handing them to the loop (the
  reader thread's share per tick).

Each also as ``*_cpu``: this thread's CPU time (time.thread_time_ns) instead of the wall clock,
which on a shared machine leaves out the time other processes held the core.

``pace_s`` > 0 sleeps that long before each tick (not timed), as the real loop does between its
deadlines: the tick then runs with caches, branch predictors and (on a VM) the vCPU gone cold,
which on this 2-core VM makes the same tick 3-4 times dearer than back to back (measured
2026-12-17: 190 -> 760 us beyond the law, the law 41 -> 115 us as it was composed then; 225 ->
832 and 22 -> 54 us with the flat law). The back-to-back figure is the code's cost; the paced one
is what a vessel's loop really takes from the CPU budget.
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
        self.inner, self.last_ns, self.last_cpu_ns = inner, 0, 0

    def update(self, *args):
        t0, c0 = time.perf_counter_ns(), time.thread_time_ns()
        out = self.inner.update(*args)
        self.last_cpu_ns, self.last_ns = time.thread_time_ns() - c0, time.perf_counter_ns() - t0
        return out


def _leader_frames(k: int, dt: float, streams_every: int = 5):
    """The relay's frames for tick k as bytes: SYSTEM_TIME, after GLOBAL_POSITION_INT and
    ATTITUDE every ``streams_every`` ticks (10 Hz at 50 Hz)."""
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.geodesy import GeoOrigin

    enc = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    t_ms = int(round(k * dt * 1e3))
    lat, lon = GeoOrigin(*ORIGIN).to_geodetic(0.0, 2.0 * k * dt)
    streams = [
        enc.global_position_int_encode(t_ms, int(round(lat * 1e7)), int(round(lon * 1e7)), 0, 0, 0, 200, 0, 9000)
        .pack(enc),
        enc.attitude_encode(t_ms, 0.0, 0.0, 1.5708, 0.0, 0.0, 0.0).pack(enc)] if k % streams_every == 0 else []
    return b"".join(streams + [enc.system_time_encode(0, t_ms).pack(enc)])


def _own_payload(k: int, dt: float) -> bytes:
    from autopilot.geodesy import GeoOrigin
    from autopilot.msgs import SCHEMA_VERSION, VesselState

    x, y = -5.0, 2.0 * k * dt
    lat, lon = GeoOrigin(*ORIGIN).to_geodetic(x, y)
    return VesselState(schema_version=SCHEMA_VERSION, vessel_id=2, stamp_ns=int(round(k * dt * 1e9)), seq=k, tick=2 * k,
                       x_n_m=x, y_e_m=y, psi_rad=1.5708, u_ms=2.0, v_ms=0.0, r_rads=0.0, lat_deg=lat,
                       lon_deg=lon).SerializeToString()


class _Capture:
    """What the loop's ticks hand to the libraries, kept to be replayed (``replay_floor``): per
    tick, the own-state payload decoded, every protobuf message serialized (copies: the loop
    refills its own), every MAVLink message framed, every datagram written, every zenoh put and
    every MCAP ``write_many``."""

    def __init__(self, proc) -> None:
        import autopilot.mavlink_send as mavlink_send

        self.ticks: list[dict] = []
        self._on = False
        self._mavlink_send, self.pack = mavlink_send, mavlink_send.pack
        mavlink_send.pack = self._packing
        for conn in proc.link.conns:
            conn.write = self._writing(conn, conn.write)
        z = proc.zenoh
        self.cmd_put, self.status_put, self.viz_put = z._cmd_pub.put, z._status_pub.put, z.publish_viz
        z.publish_cmd = lambda payload: self._op("put", (self.cmd_put, payload))
        z.publish_status = lambda payload: self._op("put", (self.status_put, payload))
        proc.viewer.publish = lambda *args: self._op("viz", args)
        write_many = proc.rec.write_many
        proc.rec.write_many = lambda items, sim, wall: (self._op("mcap", (items, sim, wall)), write_many(items, sim, wall))

    def start(self, own_payload: bytes) -> None:
        self._on = True
        self.ticks.append({"own": own_payload, "put": [], "viz": [], "mcap": [], "frames": [], "write": []})

    def stop(self) -> None:
        self._on = False

    def close(self) -> None:
        self._mavlink_send.pack = self.pack

    def _op(self, kind: str, args) -> None:
        if not self._on:
            return
        if kind == "mcap":  # the messages as the recorder got them, copied: the loop refills its own
            items, sim, wall = args
            args = ([(topic, _copy(msg), data) for topic, msg, data in items], sim, wall)
        self.ticks[-1][kind].append(args)
        if kind == "put":
            args[0](args[1])
        elif kind == "viz":
            self.viz_put(*args)

    def _packing(self, msg, link):
        if self._on:
            self.ticks[-1]["frames"].append((msg, link))
        return self.pack(msg, link)

    def _writing(self, conn, write):
        def captured(buf):
            if self._on:
                self.ticks[-1]["write"].append((write, bytes(buf)))
            return write(buf)
        return captured


def _copy(msg):
    out = type(msg)()
    out.CopyFrom(msg)
    return out


def replay_floor(cap: _Capture, log_dir: Path) -> list[float]:
    """Per tick, us: the same library work with none of the loop's logic (the floor of the tick
    beyond the law): the own state decoded, each recorded message serialized (those the loop
    sends too once, as it does), each MAVLink message framed (mavlink_frame.pack), each datagram
    written to its endpoint, each zenoh put, each write_many into a fresh MCAP of our recorder."""
    from autopilot.msgs import VesselState
    from autopilot.recorder import McapRecorder

    out = []
    rec = McapRecorder(log_dir / "floor.mcap")
    try:
        for tick in cap.ticks:
            t0 = time.perf_counter_ns()
            VesselState.FromString(tick["own"])
            for items, sim, wall in tick["mcap"]:
                rec.write_many([(topic, msg, msg.SerializeToString() if data is not None else None)
                                for topic, msg, data in items], sim, wall)
            for put, payload in tick["put"]:
                put(payload)
            for args in tick["viz"]:
                cap.viz_put(*args)
            for msg, link in tick["frames"]:
                cap.pack(msg, link)
            for write, buf in tick["write"]:
                write(buf)
            out.append((time.perf_counter_ns() - t0) / 1e3)
    finally:
        rec.close()
    return out


def measure(ticks: int, pace_s: float = 0.0, floor: bool = False, log_dir: Path | None = None) -> dict[str, list[float]]:
    """Per-tick samples in us: overhead, control, leader_rx, wall and _cpu (the first 10 %
    dropped: warm-up); with ``floor``, also ``floor``: the same ticks' library work replayed
    without the loop (replay_floor; the capture costs the ticks some µs, so measure them apart).
    ``log_dir``: keep the MCAPs there (else a temporary folder)."""
    from pymavlink.dialects.v20 import common as mavlink

    from autopilot.config import load
    from autopilot.pacing import Tick
    from autopilot.process import AutopilotProcess
    from autopilot.zenoh_link import open_session

    dt = 0.02
    out = {k + c: [] for k in ("overhead", "control", "leader_rx") for c in ("", "_cpu")}
    with tempfile.TemporaryDirectory() as tmp:
        d = log_dir or tmp
        zport = free_port()
        peer = open_session([f"tcp/127.0.0.1:{zport}"])
        cfg_path = write_vessel_config(Path(d) / "v2.toml", 2, "follower",
                                       [f"udpout:127.0.0.1:{free_port()}", f"udpin:127.0.0.1:{free_port()}"], zport,
                                       "lockstep", Path(d), {"FORM_DIST_M": 5.0, "FORM_ANG_DEG": 90.0})
        proc = AutopilotProcess(load(cfg_path))
        timed = proc.ctrl = _TimedController(proc.ctrl)
        rx = mavlink.MAVLink(None)
        rx.robust_parsing = True
        frames = [_leader_frames(k, dt) for k in range(ticks)]
        payloads = [_own_payload(k, dt) for k in range(ticks)]
        cap = _Capture(proc) if floor else None
        try:
            for k in range(ticks):
                t0, c0 = time.perf_counter_ns(), time.thread_time_ns()
                for m in rx.parse_buffer(frames[k - 1] if k else frames[0]) or []:
                    proc._on_mavlink(m)
                t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
                timed.last_ns = timed.last_cpu_ns = 0
                if pace_s > 0.0:
                    time.sleep(pace_s)
                    t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
                if cap is not None and k >= ticks // 10:
                    cap.start(payloads[k])
                proc.own_input.on_payload(payloads[k])
                proc._tick(Tick(2 * k, int(round(k * dt * 1e9)), 0))
                t2, c2 = time.perf_counter_ns(), time.thread_time_ns()
                if cap is not None:
                    cap.stop()
                if k >= ticks // 10:
                    for name, value in (("leader_rx", t1 - t0), ("leader_rx_cpu", c1 - c0),
                                        ("overhead", t2 - t1 - timed.last_ns), ("overhead_cpu", c2 - c1 - timed.last_cpu_ns),
                                        ("control", timed.last_ns), ("control_cpu", timed.last_cpu_ns)):
                        out[name].append(value / 1e3)
            assert proc.rec.messages >= 4 * (ticks - 1), "every tick recorded (status, cmd, state_in, target)"
            assert proc.vehicle.armed, "the follower armed and flew"
            if cap is not None:
                out["floor"] = replay_floor(cap, Path(d))
        finally:
            if cap is not None:
                cap.close()
            proc.close()
            peer.close()
    return out
