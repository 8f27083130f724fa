"""The autopilot process shell: zenoh link, MAVLink endpoints, fixed-rate loop, failsafes, MCAP.

Reads:
  zenoh usv/<sysid>/state            own VesselState (plant or the boat's drivers)
  MAVLink GLOBAL_POSITION_INT, ATTITUDE from FOLL_SYSID (the leader), GCS messages
Writes:
  zenoh usv/<sysid>/cmd              ActuatorCommand (follower)
  zenoh usv/<sysid>/status           ControllerStatus with loop timing (follower)
  zenoh liveliness usv/<sysid>/alive/autopilot (follower) or .../virtual-leader
  MAVLink HEARTBEAT, SYS_STATUS, GLOBAL_POSITION_INT, ATTITUDE, HOME_POSITION, NAMED_VALUE_FLOAT
  MCAP   <log_dir>/autopilot-<sysid>.mcap: one message per loop per channel

Clocks: realtime pacing uses time.monotonic() x loop.time_scale (1 on a boat; the plant's
speed-up in a sped-up SITL run, so rates, ages and extrapolation are in sim seconds) for "now"
and receive times; lockstep uses the sim
time of the own state that triggered the tick, and the leader's GLOBAL_POSITION_INT.time_boot_ms
(which a virtual leader fills with sim time) as the fix time.

Lockstep is deterministic: every autopilot sends SYSTEM_TIME (time_boot_ms = the tick's sim time)
after its telemetry of each tick, a watermark that says "everything I stamped up to here is
sent". A follower's tick at sim time t first waits (bounded) until the leader's watermark has
reached the previous tick, then uses exactly the leader messages stamped before t, in order.
The relay acknowledges each tick to the plant (an ActuatorCommand with no thrust), so it never
skips one.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")  # pymavlink picks the wire protocol from this at import: MAVLink 2

import logging
import math
import threading
import time

from pathlib import Path

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from autopilot.config import AutopilotConfig, Pacing, Role
from autopilot.control import FormationController, Geometry, VesselState
from autopilot.geodesy import GeoOrigin
from autopilot.leader import LeaderTracker
from autopilot.loop import FixedRateLoop
from autopilot.mavlink_vehicle import MavlinkVehicle, Mode, Telemetry
from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, CommandMode, ControllerStatus
from autopilot.msgs import VesselState as VesselStateMsg
from autopilot.param_store import LeaderLostAction, ParamStore
from autopilot.recorder import McapRecorder

log = logging.getLogger("usv-autopilot")
LEADER_TYPES = ("GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME")  # SYSTEM_TIME: the lockstep watermark
LOCKSTEP_LEADER_WAIT_S = 2.0  # wall: longest wait for the leader's watermark of the previous tick

# ControllerStatus fields copied from the controller's status record (NaN when it did not run)
STATUS_COPY = ("e_x_m", "e_y_m", "e_psi_rad", "dist_m", "angle_rad", "v_x", "v_y", "v_psi", "gamma_u_ms",
               "gamma_v_ms", "gamma_r_rads", "s_surge", "s_yaw", "r_ref_rads", "tau_u_unsat_n", "tau_r_unsat_nm")

UNSIGNED_REFUSED = {mav.MAVLINK_MSG_ID_PARAM_SET, mav.MAVLINK_MSG_ID_COMMAND_LONG, mav.MAVLINK_MSG_ID_COMMAND_INT,
                    mav.MAVLINK_MSG_ID_SETUP_SIGNING}


def load_signing_key(path) -> bytes:
    """32-byte MAVLink 2 secret: 64 hex characters, 32 raw bytes, or a passphrase (SHA-256 of it,
    as MAVProxy's `signing setup PASSPHRASE` does)."""
    import hashlib

    raw = Path(path).read_bytes()
    text = raw.strip()
    if len(text) == 64:
        try:
            return bytes.fromhex(text.decode())
        except (ValueError, UnicodeDecodeError):
            pass
    if len(raw) == 32:
        return raw
    return hashlib.sha256(text).digest()


class AutopilotProcess:
    def __init__(self, cfg: AutopilotConfig) -> None:
        from autopilot.zenoh_link import open_session

        self.cfg = cfg
        self.stop = threading.Event()
        self.store = ParamStore(cfg.param_file, cfg.params)
        for e in self.store.load_errors:
            log.warning("%s", e)
        self.ctrl = FormationController(self.store.controller_params())
        self.origin = GeoOrigin(cfg.origin_lat_deg, cfg.origin_lon_deg)
        self.tracker = self._new_tracker()
        self.lock = threading.RLock()
        self.own: VesselStateMsg | None = None
        self.own_rx_s = -math.inf
        self.state_event = threading.Event()
        self.rejected_state = 0
        self.conns = [mavutil.mavlink_connection(ep, source_system=cfg.sysid, source_component=1, dialect="common")
                      for ep in cfg.endpoints]
        self.send_lock = threading.Lock()
        self.unsigned_refused = 0
        if cfg.signing_key_file is not None:
            key = load_signing_key(cfg.signing_key_file)  # never logged
            for c in self.conns:
                c.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=self._allow_unsigned)
            log.info("MAVLink 2 signing on (key from %s)", cfg.signing_key_file)
        self.vehicle = MavlinkVehicle(cfg.sysid, self.store, self._send_all, armed=cfg.arm_on_start,
                                      mode=Mode.FOLLOW, on_param_change=self._on_param_change)
        self.session = open_session(["tcp/127.0.0.1:0"], [cfg.zenoh_endpoint])
        self.state_sub = self.session.declare_subscriber(f"usv/{cfg.sysid}/state", self._on_state)
        self.cmd_pub = self.session.declare_publisher(f"usv/{cfg.sysid}/cmd")
        self.status_pub = self.session.declare_publisher(f"usv/{cfg.sysid}/status")
        role = "virtual-leader" if cfg.role is Role.VIRTUAL_LEADER else "autopilot"  # the plant waits for autopilots
        self.token = self.session.liveliness().declare_token(f"usv/{cfg.sysid}/alive/{role}")
        cfg.log_dir.mkdir(parents=True, exist_ok=True)
        self.rec = McapRecorder(cfg.log_dir / f"autopilot-{cfg.sysid}.mcap")
        self.rec.add_metadata("config", {"sysid": cfg.sysid, "role": cfg.role.value, "rate_hz": cfg.rate_hz,
                                         "pacing": cfg.pacing.value, "source": cfg.source})
        self.seq = 0
        self.failsafe = False
        self.failsafe_since_s = None
        self.hold_point: VesselState | None = None
        self.last_leader: VesselState | None = None
        self.leader_cv = threading.Condition(self.lock)
        self.pending_leader: list = []  # lockstep: leader messages not yet due (stamped at or after the loop's time)
        self.leader_watermark_ns = -1  # lockstep: the leader's latest SYSTEM_TIME (or any message) stamp
        self.leader_keeping_pace = True  # lockstep: wait for the watermark (False after a timeout, until it catches up)
        self.prev_stamp_ns: int | None = None
        self.waiting_for_leader = True  # no leader estimate yet since start: zero command, no failsafe
        self.announced_waiting = False
        self.readers = [threading.Thread(target=self._reader, args=(c,), daemon=True) for c in self.conns]
        self.t_start = time.monotonic()
        # rate_hz is in sim time: with a sped-up plant the loop ticks time_scale times faster in wall time
        self.loop_timer = FixedRateLoop(cfg.rate_hz * cfg.time_scale, time.monotonic, self.stop.wait)
        self.compute_ns_max = 0

    # --- inputs --------------------------------------------------------------------------
    def _new_tracker(self) -> LeaderTracker:
        return LeaderTracker(self.origin, timeout_s=self.store.get("FS_LEAD_TMO_S"), max_extrapolation_s=0.5)

    def _clock(self) -> float:
        """Realtime "now" in sim seconds: the wall clock scaled by the plant's speed-up."""
        return time.monotonic() * self.cfg.time_scale

    def _now(self) -> float:
        if self.cfg.pacing is Pacing.LOCKSTEP and self.own is not None:
            return self.own.stamp_ns * 1e-9
        return self._clock()

    def _on_state(self, sample) -> None:
        try:
            m = VesselStateMsg.FromString(sample.payload.to_bytes())
        except Exception:  # noqa: BLE001 - any decode error is a bad payload
            self.rejected_state += 1
            return
        vals = (m.x_n_m, m.y_e_m, m.psi_rad, m.u_ms, m.v_ms, m.r_rads)
        if m.schema_version != SCHEMA_VERSION or m.vessel_id != self.cfg.sysid or not all(map(math.isfinite, vals)):
            self.rejected_state += 1
            self.vehicle.counters["rejected_input"] += 1
            return
        with self.lock:
            self.own = m
            self.own_rx_s = self._clock()
        self.state_event.set()

    def _reader(self, conn) -> None:
        while not self.stop.is_set():
            try:
                msg = conn.recv_match(blocking=True, timeout=0.2)
            except Exception as exc:  # noqa: BLE001 - socket errors, malformed frames
                self.vehicle.counters["rejected_input"] += 1
                log.debug("mavlink read error: %s", exc)
                continue
            if msg is None or msg.get_type() == "BAD_DATA":
                if msg is not None:
                    self.vehicle.counters["rejected_input"] += 1
                continue
            src = msg.get_srcSystem()
            if src == self.cfg.sysid:
                continue
            t = msg.get_type()
            if src == self.store.get("FOLL_SYSID") and t in LEADER_TYPES:
                with self.lock:
                    if self.cfg.pacing is Pacing.LOCKSTEP:
                        if t != "SYSTEM_TIME":
                            self.pending_leader.append(msg)
                        self.leader_watermark_ns = max(self.leader_watermark_ns, msg.time_boot_ms * 1_000_000)
                        self.leader_cv.notify_all()
                    elif t != "SYSTEM_TIME":
                        self._feed_leader(msg, self._clock())
                continue
            self.vehicle.handle(msg, self._now())

    def _feed_leader(self, msg, rx_s: float) -> None:
        if msg.get_type() == "GLOBAL_POSITION_INT":
            ok = self.tracker.on_global_position_int(rx_s, msg.lat, msg.lon, msg.vx, msg.vy, msg.hdg)
        else:
            ok = self.tracker.on_attitude(rx_s, msg.yawspeed)
        if not ok:
            self.vehicle.counters["rejected_input"] += 1

    def _feed_due_leader(self, now_ns: int) -> None:
        """Lockstep (under self.lock): wait until the leader's watermark reaches the previous tick,
        then feed the tracker, in arrival order, the leader messages stamped before now."""
        if self.prev_stamp_ns is not None and self.leader_keeping_pace:
            end = time.monotonic() + LOCKSTEP_LEADER_WAIT_S
            while self.leader_watermark_ns < self.prev_stamp_ns and not self.stop.is_set():
                left = end - time.monotonic()
                if left <= 0:
                    self.leader_keeping_pace = False
                    log.info("lockstep: leader %d is not keeping pace; not waiting for it", self.store.get("FOLL_SYSID"))
                    break
                self.leader_cv.wait(left)
        elif self.prev_stamp_ns is not None and self.leader_watermark_ns >= self.prev_stamp_ns:
            self.leader_keeping_pace = True
        self.prev_stamp_ns = now_ns
        due = [m for m in self.pending_leader if m.time_boot_ms * 1_000_000 < now_ns]
        if due:
            self.pending_leader = [m for m in self.pending_leader if m.time_boot_ms * 1_000_000 >= now_ns]
            for m in due:
                self._feed_leader(m, m.time_boot_ms * 1e-3)

    def _allow_unsigned(self, mav_obj, msg_id: int) -> bool:
        """With signing on, unsigned telemetry passes; unsigned PARAM_SET, COMMAND_* and
        SETUP_SIGNING are refused and counted."""
        if msg_id in UNSIGNED_REFUSED:
            self.unsigned_refused += 1
            self.vehicle.counters["unsigned_refused"] += 1
            return False
        return True

    def _send_all(self, msg) -> None:
        with self.send_lock:
            for c in self.conns:
                try:
                    c.mav.send(msg)
                except OSError as exc:  # a GCS port that is not there yet: keep flying
                    log.debug("mavlink send failed: %s", exc)

    def _on_param_change(self, name: str) -> None:
        from autopilot.control.params import PARAMS_BY_NAME

        with self.lock:
            if name in PARAMS_BY_NAME:
                self.ctrl = self.ctrl.with_params(self.store.controller_params())
            if name == "FS_LEAD_TMO_S":
                self.tracker.timeout_s = self.store.get("FS_LEAD_TMO_S")
            elif name == "FOLL_SYSID":  # a different vessel: forget the old one's fixes
                self.tracker = self._new_tracker()
                self.pending_leader, self.leader_watermark_ns, self.leader_keeping_pace = [], -1, True
        log.info("parameter %s = %r", name, self.store.get(name))

    # --- the loop ------------------------------------------------------------------------
    def run(self) -> int:
        for r in self.readers:
            r.start()
        log.info("autopilot %d (%s) %s at %.0f Hz, zenoh %s, mavlink %s", self.cfg.sysid, self.cfg.role.value,
                 self.cfg.pacing.value, self.cfg.rate_hz, self.cfg.zenoh_endpoint, ", ".join(self.cfg.endpoints))
        print("ready", flush=True)
        last_tick = -1
        while not self.stop.is_set():
            if self.cfg.pacing is Pacing.LOCKSTEP:
                if not self.state_event.wait(0.2):
                    self.vehicle.keepalive(time.monotonic(), self.failsafe)  # no plant tick: heartbeats go on
                    continue
                self.state_event.clear()
                with self.lock:
                    own = self.own
                if own is None or own.tick == last_tick:
                    continue
                last_tick = own.tick
                timing = (own.tick, own.stamp_ns, 0)
            else:
                tt = self.loop_timer.wait_next()
                if self.stop.is_set():
                    break
                timing = (tt.tick, int(tt.deadline_s * 1e9), int(tt.lateness_s * 1e9))
            self._tick(*timing)
        return 0

    def _tick(self, tick: int, deadline_ns: int, lateness_ns: int) -> None:
        try:
            self._tick_inner(tick, deadline_ns, lateness_ns)
        except Exception:  # noqa: BLE001 - the loop never dies: count, log, zero the command
            self.vehicle.counters["loop_errors"] += 1
            log.exception("tick %d failed; commanding zero", tick)
            try:
                self.cmd_pub.put(ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=self.cfg.sysid, seq=self._next_seq(),
                                                 mode=CommandMode.COMMAND_MODE_STOP).SerializeToString())
            except Exception:  # noqa: BLE001
                pass

    def _next_seq(self) -> int:
        self.seq += 1
        return self.seq

    def _tick_inner(self, tick: int, deadline_ns: int, lateness_ns: int) -> None:
        t0 = time.monotonic_ns()
        now = self._now()
        with self.lock:
            own_msg, own_rx = self.own, self.own_rx_s
            if self.cfg.pacing is Pacing.LOCKSTEP and own_msg is not None and self.cfg.role is Role.FOLLOWER:
                self._feed_due_leader(own_msg.stamp_ns)
            leader = self.tracker.estimate(now)
            leader_age = self.tracker.age_s(now)
        state_age = (self._clock() - own_rx) if self.cfg.pacing is Pacing.REALTIME else 0.0
        if self.cfg.role is Role.VIRTUAL_LEADER:  # relay: record what was relayed, with the loop timing
            stamp = own_msg.stamp_ns if own_msg is not None else 0
            self._next_seq()
            status = self._status(stamp, tick, None, 0.0, 0.0, deadline_ns, lateness_ns, time.monotonic_ns() - t0,
                                  leader_age, state_age)
            wall = time.time_ns()
            self.rec.write(f"usv/{self.cfg.sysid}/status", status, stamp, wall)
            if own_msg is not None:
                self.rec.write(f"usv/{self.cfg.sysid}/state_in", own_msg, stamp, wall)
            self.vehicle.tick(now, self._telemetry(own_msg))
            if self.cfg.pacing is Pacing.LOCKSTEP and own_msg is not None:
                self.vehicle.system_time(own_msg.stamp_ns // 1_000_000)  # watermark for the followers
                # acknowledge the tick once its telemetry is out: the plant waits for this
                self.cmd_pub.put(ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=self.cfg.sysid,
                                                 stamp_ns=stamp, seq=self.seq, state_tick=own_msg.tick,
                                                 mode=CommandMode.COMMAND_MODE_MANUAL).SerializeToString())
            return
        stale_own = own_msg is None or state_age > self.store.get("FS_STATE_TMO_S")
        own = None if own_msg is None else VesselState(own_msg.x_n_m, own_msg.y_e_m, own_msg.psi_rad, own_msg.u_ms,
                                                        own_msg.v_ms, own_msg.r_rads)
        if self.cfg.role is Role.LEADER:
            target, geom, mode_used = self._path_target(now, own)
        else:
            target, geom, mode_used = self._target(now, own, leader)
        tau_u = tau_r = 0.0
        st = None
        if not stale_own and self.vehicle.armed and target is not None:
            cmd, st = self.ctrl.update(1.0 / self.cfg.rate_hz, own, target, geom)
            tau_u, tau_r = cmd.tau_u_n, cmd.tau_r_nm
        stamp = own_msg.stamp_ns if own_msg is not None else 0
        cmd_msg = ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=self.cfg.sysid, stamp_ns=stamp, seq=self._next_seq(),
                                  state_tick=own_msg.tick if own_msg is not None else 0, tau_u_n=tau_u, tau_r_nm=tau_r,
                                  mode=mode_used)
        self.cmd_pub.put(cmd_msg.SerializeToString())
        compute_ns = time.monotonic_ns() - t0
        status = self._status(stamp, tick, st, tau_u, tau_r, deadline_ns, lateness_ns, compute_ns, leader_age, state_age)
        self.status_pub.put(status.SerializeToString())
        wall = time.time_ns()
        self.rec.write(f"usv/{self.cfg.sysid}/status", status, stamp, wall)
        self.rec.write(f"usv/{self.cfg.sysid}/cmd", cmd_msg, stamp, wall)
        if own_msg is not None:
            self.rec.write(f"usv/{self.cfg.sysid}/state_in", own_msg, stamp, wall)
        if target is not None:  # what the controller tracked: the leader estimate, hold point or path point
            self.rec.write(f"usv/{self.cfg.sysid}/target", VesselStateMsg(
                schema_version=SCHEMA_VERSION, vessel_id=self.store.get("FOLL_SYSID"), stamp_ns=stamp, seq=self.seq,
                tick=own_msg.tick if own_msg is not None else 0, x_n_m=target.x_m, y_e_m=target.y_m,
                psi_rad=target.psi_rad, u_ms=target.u_ms, v_ms=target.v_ms, r_rads=target.r_rads,
                kinematic=True), stamp, wall)
        telem = self._telemetry(own_msg)
        if st is not None:
            telem.dist_err_m = st.dist_m - geom.dist_m
            telem.angle_err_rad = math.remainder(st.angle_rad - geom.angle_rad, 2 * math.pi)
        self.vehicle.tick(now, telem)
        if self.cfg.pacing is Pacing.LOCKSTEP and own_msg is not None:
            self.vehicle.system_time(own_msg.stamp_ns // 1_000_000)  # watermark for vessels following this one

    def _target(self, now, own, leader):
        """(leader state to track, geometry, command mode) after mode and failsafe logic."""
        geom = Geometry(self.store.get("FORM_DIST_M"), math.radians(self.store.get("FORM_ANG_DEG")))
        mode = self.vehicle.mode
        if mode is Mode.MANUAL:
            return None, geom, CommandMode.COMMAND_MODE_MANUAL
        if mode is Mode.HOLD or own is None:
            return self._hold(own), Geometry(0.0, 0.0), CommandMode.COMMAND_MODE_HOLD
        if leader is None and self.waiting_for_leader:
            # never heard the leader since start: not a failsafe (nothing was lost), no motion
            if not self.announced_waiting:
                self.announced_waiting = True
                self.vehicle.statustext(f"waiting for leader (sysid {self.store.get('FOLL_SYSID')})")
            return None, geom, CommandMode.COMMAND_MODE_STOP
        if leader is not None:
            if self.waiting_for_leader:
                self.waiting_for_leader = False
                self.vehicle.statustext("leader heard: formation started")
                log.info("leader heard")
            if self.failsafe:
                self.failsafe = False
                self.hold_point = None
                self.vehicle.statustext("leader back: formation resumed")
                log.info("leader back")
            self.last_leader = leader
            return leader, geom, CommandMode.COMMAND_MODE_FORMATION
        if not self.failsafe:
            self.failsafe = True
            self.failsafe_since_s = now
            act = LeaderLostAction(self.store.get("FS_LEAD_ACT"))
            self.vehicle.statustext(f"FAILSAFE leader lost: {act.name}", 2)
            log.warning("leader lost (age %.2f s): %s", self.tracker.age_s(now), act.name)
        act = LeaderLostAction(self.store.get("FS_LEAD_ACT"))
        if act is LeaderLostAction.STOP:
            return None, geom, CommandMode.COMMAND_MODE_STOP
        if act is LeaderLostAction.CONTINUE and self.last_leader is not None \
                and now - self.failsafe_since_s <= self.store.get("FS_GRACE_S"):
            r_then = self.tracker.yaw_rate(self.tracker.fix.rx_time_s)
            target = self.tracker.estimate(now, timeout_s=math.inf, max_extrapolation_s=math.inf, r_rads=r_then)
            return target, geom, CommandMode.COMMAND_MODE_FORMATION
        return self._hold(own), Geometry(0.0, 0.0), CommandMode.COMMAND_MODE_HOLD

    def _path_target(self, now, own):
        """Leader role: the moving point of LEAD_PATH, started where the control point is."""
        if own is None or self.vehicle.mode is not Mode.FOLLOW:
            return (None, Geometry(0.0, 0.0), CommandMode.COMMAND_MODE_MANUAL) if self.vehicle.mode is Mode.MANUAL \
                else (self._hold(own), Geometry(0.0, 0.0), CommandMode.COMMAND_MODE_HOLD)
        from autopilot.param_store import LeaderPath
        from autopilot.paths import Circle, StraightLine, Waypoints

        key = tuple(self.store.get(n) for n in ("LEAD_PATH", "LEAD_SPEED_MS", "LEAD_HDG_DEG", "LEAD_RADIUS_M", "LEAD_TURN"))
        if getattr(self, "_path_key", None) != key:  # (re)start the path from here when a parameter changes
            d = self.store.get("CP_OFFSET_M")
            x0, y0 = own.x_m + d * math.cos(own.psi_rad), own.y_m + d * math.sin(own.psi_rad)
            kind, speed, hdg, radius, turn = key
            psi = math.radians(hdg)
            if kind == LeaderPath.WAYPOINTS and len(self.cfg.waypoints) >= 2 and speed > 0:
                # from the control point to the first waypoint, then along the list
                self._path = Waypoints(((x0, y0), *self.cfg.waypoints), speed, radius)
            elif kind == LeaderPath.CIRCLE:
                self._path = Circle(x0, y0, psi, speed, radius, turn or 1)
            else:
                if kind == LeaderPath.WAYPOINTS:
                    log.warning("LEAD_PATH = waypoints but the vessel file has fewer than 2: flying a line")
                self._path = StraightLine(x0, y0, psi, speed)
            self._path_key, self._path_t0 = key, now
        self.hold_point = None
        return VesselState(*self._path.state(now - self._path_t0)), Geometry(0.0, 0.0), CommandMode.COMMAND_MODE_FORMATION

    def _hold(self, own):
        """Station keeping: a stationary target where the control point was when HOLD began."""
        if own is None:
            return None
        if self.hold_point is None:
            d = self.store.get("CP_OFFSET_M")
            self.hold_point = VesselState(own.x_m + d * math.cos(own.psi_rad), own.y_m + d * math.sin(own.psi_rad),
                                          own.psi_rad, 0.0, 0.0, 0.0)
        return self.hold_point

    def _telemetry(self, own_msg) -> Telemetry:
        if own_msg is None:
            return Telemetry(int((time.monotonic() - self.t_start) * 1e3), failsafe=self.failsafe)
        boot_ms = own_msg.stamp_ns // 1_000_000 if self.cfg.pacing is Pacing.LOCKSTEP else \
            int((time.monotonic() - self.t_start) * 1e3)
        return Telemetry(boot_ms, own_msg.lat_deg, own_msg.lon_deg, own_msg.x_n_m, own_msg.y_e_m, own_msg.psi_rad,
                         own_msg.u_ms, own_msg.v_ms, own_msg.r_rads, failsafe=self.failsafe)

    def _status(self, stamp, tick, st, tau_u, tau_r, deadline_ns, lateness_ns, compute_ns, leader_age, state_age):
        nan = math.nan
        m = ControllerStatus(schema_version=SCHEMA_VERSION, vessel_id=self.cfg.sysid, stamp_ns=stamp, seq=self.seq,
                             tau_u_n=tau_u, tau_r_nm=tau_r, tick=tick, deadline_ns=deadline_ns, lateness_ns=lateness_ns,
                             compute_ns=compute_ns,
                             leader_age_ns=int(min(leader_age, 1e9) * 1e9) if math.isfinite(leader_age) else -1,
                             state_age_ns=int(min(state_age, 1e9) * 1e9) if math.isfinite(state_age) else -1)
        for f in STATUS_COPY:
            setattr(m, f, nan if st is None else float(getattr(st, f)))
        if st is not None:
            m.sat_u, m.sat_r, m.fault = bool(st.sat_u), bool(st.sat_r), bool(st.fault)
        m.mode, m.failsafe, m.overruns = int(self.vehicle.mode), self.failsafe, self.loop_timer.overruns
        return m

    def close(self) -> None:
        self.stop.set()
        for r in self.readers:
            if r.is_alive():
                r.join(timeout=1.0)
        self.rec.add_metadata("params", {k: (int(v) if isinstance(v, bool) else v) for k, v in self.store.values.items()})
        self.rec.add_metadata("counters", {"rejected_state": self.rejected_state,
                                           "unsigned_refused": self.unsigned_refused,
                                           "overruns": self.loop_timer.overruns,
                                           **{k: v for k, v in self.vehicle.counters.items()}})
        self.rec.close()
        for obj in (self.state_sub, self.token):
            try:
                obj.undeclare()
            except Exception:  # noqa: BLE001
                pass
        self.session.close()
        for c in self.conns:
            c.close()
        log.info("stopped")
