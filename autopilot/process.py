"""The autopilot process: one vessel's parts wired into one fixed-rate loop.

Reads:
  zenoh usv/<sysid>/state            own VesselState (plant or the boat's drivers)  -> own_state.py
  MAVLink GLOBAL_POSITION_INT, ATTITUDE from FOLL_SYSID (the leader)               -> leader_input.py
  MAVLink GCS messages (params, commands, modes)                                   -> mavlink_vehicle.py
Writes:
  zenoh usv/<sysid>/cmd              ActuatorCommand (roles that command: follower, leader)
  zenoh usv/<sysid>/status           ControllerStatus with loop timing (same roles)
  zenoh liveliness usv/<sysid>/alive/autopilot (or .../virtual-leader for the relay)
  MAVLink HEARTBEAT, SYS_STATUS, GLOBAL_POSITION_INT, GPS_RAW_INT, ATTITUDE, VFR_HUD, BATTERY_STATUS,
         EXTENDED_SYS_STATE, HOME_POSITION, NAMED_VALUE_FLOAT, MISSION_CURRENT (leader)
  MCAP   <log_dir>/autopilot-<sysid>.mcap: one message per loop per channel (a new file per start:
         autopilot-<sysid>-r<N>.mcap after a restart, recorder.py); parameters in its metadata at
         start and, final, with the counters at close; the viewer channels in Foxglove's schemas
         (viz.py: usv/<sysid>/fix, tf, scene at 10 Hz of sim time, log per STATUSTEXT), which
         also go to zenoh viz/usv/<sysid>/... for a live viewer

Parts: the role (roles/: what to track, in which mode), the pacer (pacing.py: real time or
lockstep), the MAVLink link (mavlink_link.py) and the zenoh link (zenoh_link.py), the controller
(control/), the recorder, the pre-arm checks (prearm.py), the battery source (battery.py) and,
for a leader, its mission (mission.py, mavlink_mission.py). Each tick: own state + leader
estimate -> (auto-arm) -> role plan -> controller -> command, battery, status, record, telemetry.

Clocks: realtime pacing uses time.monotonic() x loop.time_scale (1 on a boat; the plant's
speed-up in a sped-up SITL run, so rates, ages and extrapolation are in sim seconds) for "now"
and receive times; lockstep uses the sim time of the own state that triggered the tick, and the
leader's GLOBAL_POSITION_INT.time_boot_ms (which a virtual leader fills with sim time) as the fix
time.

Lockstep is deterministic: after each tick's telemetry every autopilot sends SYSTEM_TIME (the
watermark leader_input.py waits for) and the relay acknowledges the tick to the plant with a
no-thrust ActuatorCommand (so it never skips one).
"""

from __future__ import annotations

import contextlib
import logging
import math
import sys
import threading
import time
from collections import Counter

from autopilot.config import AutopilotConfig, Pacing
from autopilot.control import FormationController
from autopilot.control.geometry import slot_position
from autopilot.control.params import PARAMS_BY_NAME
from autopilot.geodesy import GeoOrigin
from autopilot.frame_screen import ScreenRule
from autopilot.leader_input import LEADER_MSG_IDS, LeaderInput
from autopilot.mavlink_link import MavlinkLink
from autopilot.mavlink_vehicle import VEHICLE_MSG_IDS, MavlinkVehicle
from autopilot.msgs import ActuatorCommand, CommandMode, ControllerStatus
from autopilot.msgs import VesselState as VesselStateMsg
from autopilot.navigation import Navigator
from autopilot.own_state import OwnStateInput, as_vessel_state
from autopilot.pacing import LockstepPacer, RealtimePacer, Tick
from autopilot.param_store import ParamStore
from autopilot.readiness import Readiness, make_mission
from autopilot.recorder import McapRecorder
from autopilot.records import (command_message, new_epoch, status_message, stop_message, target_message,
                               tick_topics)
from autopilot.roles import make_role
from autopilot.rt_sched import raise_loop_priority, settle_heap
from autopilot.viz import ViewerFeed
from autopilot.zenoh_link import ZenohLink

log = logging.getLogger("usv-autopilot")


def params_metadata(store: ParamStore) -> dict:
    return {k: (int(v) if isinstance(v, bool) else v) for k, v in store.values.items()}


def close_recorder(rec: McapRecorder, store: ParamStore, counters: dict) -> None:
    """The run's parameters and counters as the MCAP's metadata, then its summary and index."""
    rec.add_metadata("params", params_metadata(store))
    rec.add_metadata("counters", counters)
    rec.close()


def open_recorder(cfg: AutopilotConfig, store: ParamStore) -> McapRecorder:
    """A new MCAP for this start (never an old one truncated: recorder.py), with the config and
    the parameters at start: a killed process's log still says which slot it flew."""
    cfg.log_dir.mkdir(parents=True, exist_ok=True)
    rec = McapRecorder(cfg.log_dir / f"autopilot-{cfg.sysid}.mcap")
    rec.add_metadata("config", {"sysid": cfg.sysid, "role": cfg.role.value, "rate_hz": cfg.rate_hz,
                                "pacing": cfg.pacing.value, "source": cfg.source})
    rec.add_metadata("params", params_metadata(store))
    log.info("recording to %s", rec.path)
    return rec


class TickLog:
    """What one tick records: to the MCAP one message per channel (status, cmd, own state used,
    tracked target), and the viewer channels (viz.py: MCAP and zenoh)."""

    def __init__(self, sysid: int, rec: McapRecorder, store: ParamStore, viewer: ViewerFeed) -> None:
        self.topics, self.rec, self.store, self.viewer = tick_topics(sysid), rec, store, viewer
        self.target_msg = VesselStateMsg()  # filled each tick (records.py)

    def record(self, stamp: int, state_tick: int, seq: int, status: tuple, own: tuple, plan, cmd: tuple | None) -> None:
        """``status``, ``own`` (the state the tick used, its message None before the first) and
        ``cmd`` (None: no command) as (message, its bytes as sent or received): recorded as they
        are, not encoded again."""
        wall, topics = time.time_ns(), self.topics
        items = [(topics["status"], *status)]  # one write_many: the tick's messages share one instant
        if cmd is not None:
            items.append((topics["cmd"], *cmd))
        own_msg = own[0]
        if own_msg is not None:
            items.append((topics["state_in"], *own))
        if plan is not None and plan.target is not None:
            items.append((topics["target"], target_message(self.store.get("FOLL_SYSID"), stamp, seq, state_tick,
                                                           plan.target, out=self.target_msg), None))
        self.rec.write_many(items, stamp, wall)
        point = None if plan is None or plan.target is None else slot_position(plan.target, plan.geometry)
        self.viewer.record(stamp, wall, own_msg, point)


def screen_rule(sysid: int, store: ParamStore, role) -> ScreenRule:
    """What a vessel reads over MAVLink, and from whom; its link drops the rest unparsed."""
    return ScreenRule(sysid, VEHICLE_MSG_IDS, LEADER_MSG_IDS, int(store.get("FOLL_SYSID")) if role.tracks_leader else None)


def announce(cfg: AutopilotConfig) -> None:
    log.info("autopilot %d (%s) %s at %.0f Hz, zenoh %s, mavlink %s", cfg.sysid, cfg.role.value, cfg.pacing.value,
             cfg.rate_hz, cfg.zenoh_endpoint, ", ".join(cfg.endpoints))
    sys.stdout.write("ready\n")  # one write: with --host-many, vessels' threads say it at once
    sys.stdout.flush()


class AutopilotProcess:
    def __init__(self, cfg: AutopilotConfig, hosted: bool = False) -> None:  # hosted: host_many.py runs its loop
        self.cfg = cfg
        self.lockstep = cfg.pacing is Pacing.LOCKSTEP
        self.stop = threading.Event()
        self.store = ParamStore(cfg.param_file, cfg.params)
        for e in self.store.load_errors:  # a corrupt file (moved aside) is an error, a refused value a warning
            (log.error if "unreadable" in e else log.warning)("%s", e)
        self.ctrl = FormationController(self.store.controller_params())
        self.nav = Navigator.from_params(self.store.controller_params())  # None: NAV_ENABLE = 0
        self.counters: Counter = Counter()
        self.rec = open_recorder(cfg, self.store)  # first: a bad log dir fails before any socket or zenoh session
        self.link = MavlinkLink(cfg.sysid, cfg.endpoints, self.counters, cfg.signing_key_file, cfg.signing_state_file,
                                screen_rule=ScreenRule(cfg.sysid, VEHICLE_MSG_IDS))  # + the leader, below
        self.viewer = ViewerFeed(cfg.sysid, self.store.get("CP_OFFSET_M"), self.rec.write)  # + zenoh, below
        self.vehicle = MavlinkVehicle(cfg.sysid, self.store, self.viewer.tap(self.link.send),
                                      on_param_change=self._on_param_change, counters=self.counters)
        self.own_input = OwnStateInput(cfg.sysid, self._clock, self.counters)
        origin = GeoOrigin(cfg.origin_lat_deg, cfg.origin_lon_deg)
        self.leader_input = LeaderInput(self.store, origin, self.lockstep, self._clock, self.counters)
        self.role = make_role(cfg.role, self.store, self.vehicle, self.leader_input, cfg.waypoints,
                              make_mission(cfg, self.vehicle, self.store, self.counters, origin))
        self.link.set_screen_rule(screen_rule(cfg.sysid, self.store, self.role))
        self.ready = Readiness(cfg, self.store, self.vehicle, self.role, self.own_input, self.leader_input,
                               self._clock, self._now)
        self.rec.on_fail = self.ready.recording_failed
        self.zenoh = ZenohLink(cfg.sysid, cfg.zenoh_endpoint, self.role.liveliness, self.own_input.on_sample,
                               self.ready.plant_alive, cfg.zenoh_namespace, pull_state=hosted and not self.lockstep)
        self.viewer.publish = self.zenoh.publish_viz
        self.tick_log = TickLog(cfg.sysid, self.rec, self.store, self.viewer)
        self.seq, self.epoch = 0, new_epoch()  # commands: order within this start's epoch
        self._msgs = (ActuatorCommand(), ControllerStatus())  # filled each tick (records.py)
        self.t_start = time.monotonic()
        self.pacer = (LockstepPacer(self.own_input, self._keep_gcs_fed) if self.lockstep
                      else RealtimePacer(cfg.rate_hz, cfg.time_scale, self.stop))

    # --- clocks and inputs ---------------------------------------------------------------
    def _clock(self) -> float:
        """Realtime "now" in sim seconds: the wall clock scaled by the plant's speed-up."""
        return time.monotonic() * self.cfg.time_scale

    def _now(self) -> float:
        own, _ = self.own_input.latest()
        return own.stamp_ns * 1e-9 if self.lockstep and own is not None else self._clock()

    def _on_mavlink(self, msg) -> None:
        """Reader threads: the leader's telemetry to the tracker, everything else to the vehicle."""
        if self.role.tracks_leader and self.leader_input.accepts(msg):
            self.leader_input.handle(msg)
        else:
            self.vehicle.handle(msg, self._now())

    def _on_param_change(self, name: str) -> None:
        if name in PARAMS_BY_NAME:
            self.ctrl = self.ctrl.with_params(self.store.controller_params())
            self.nav = Navigator.carry(self.nav, self.store.controller_params())
        self.leader_input.on_param_change(name)
        if name == "FOLL_SYSID":
            self.link.set_screen_rule(screen_rule(self.cfg.sysid, self.store, self.role))
        if name == "CP_OFFSET_M":
            self.viewer.viz.set_cp_offset(self.store.get(name))
        self.ready.on_param_change(name)
        log.info("parameter %s = %r", name, self.store.get(name))

    def _boot_ms(self, own) -> int:  # lockstep: sim time
        return own.stamp_ns // 1_000_000 if self.lockstep and own is not None else int((time.monotonic() - self.t_start) * 1e3)

    def _keep_gcs_fed(self) -> None:
        """Lockstep with no plant tick for a while: heartbeats go on."""
        self.vehicle.keepalive(time.monotonic(), self.role.failsafe or self.ready.source_lost)

    # --- the loop ------------------------------------------------------------------------
    def request_stop(self) -> None:
        """From a signal handler: the loop ends within one tick (or 0.2 s in lockstep)."""
        self.stop.set()
        self.own_input.event.set()

    def start(self, rt_priority: bool = False, udp_readers: bool = True) -> None:
        """MAVLink readers (not for UDP if the host reads them: host_many.py), priority, "ready"."""
        self.link.start(self._on_mavlink, udp_readers)
        settle_heap()  # no full garbage collection of the start-up heap in the loop (rt_sched.py)
        if rt_priority:  # this thread only, after the readers: a thread inherits its creator's policy
            raise_loop_priority(self.cfg.rt_priority, self.counters)
        announce(self.cfg)

    def run(self) -> int:
        self.start(rt_priority=True)
        while not self.stop.is_set():
            tick = self.pacer.next_tick()
            if tick is not None and not self.stop.is_set():
                self._tick(tick)
        return 0

    def _tick(self, tick: Tick) -> None:
        self.link.hold()  # the tick's frames go out together, one datagram per endpoint (mavlink_send.py)
        try:
            self._step(tick)
        except Exception:  # noqa: BLE001 - the loop never dies: count, log, zero the command
            self.counters["loop_errors"] += 1
            log.exception("tick %d failed; commanding zero", tick.index)
            with contextlib.suppress(Exception):  # the zero command is best effort
                self.seq += 1
                self.zenoh.publish_cmd(stop_message(self.cfg.sysid, self.seq, epoch=self.epoch).SerializeToString())
        finally:
            self.link.release()

    def _step(self, tick: Tick) -> None:
        t0 = time.monotonic_ns()
        self.viewer.start_tick()
        now = self._now()
        own_msg, own_rx, own_data = self.own_input.latest_with_payload()
        if self.lockstep and self.role.tracks_leader and own_msg is not None:
            self.leader_input.advance_to(own_msg.stamp_ns, self.stop)
        leader, leader_age = self.leader_input.snapshot(now)
        state_age = 0.0 if self.lockstep else self._clock() - own_rx
        stamp, state_tick = (own_msg.stamp_ns, own_msg.tick) if own_msg is not None else (0, 0)
        own = as_vessel_state(own_msg)
        own = own if own is None or self.nav is None else self.nav.update(1.0 / self.cfg.rate_hz, own)
        self.ready.before_plan()  # arm_on_start: arms at the first tick the pre-arm checks pass
        plan = self.role.plan(now, own, leader) if self.role.commands else None
        self.seq += 1
        tau_u, tau_r, st, cmd = 0.0, 0.0, None, None  # cmd: (the command message, its bytes)
        if plan is not None:
            stale_own = own_msg is None or state_age > self.store.get("FS_STATE_TMO_S")
            if not stale_own and self.vehicle.armed and plan.target is not None:
                out, st = self.ctrl.update(1.0 / self.cfg.rate_hz, own, plan.target, plan.geometry)
                tau_u, tau_r = out.tau_u_n, out.tau_r_nm
            cmd_msg = command_message(self.cfg.sysid, stamp, self.seq, state_tick, tau_u, tau_r, plan.mode,
                                      epoch=self.epoch, out=self._msgs[0])
            cmd = (cmd_msg, cmd_msg.SerializeToString())
            self.zenoh.publish_cmd(cmd[1])
        status = status_message(sysid=self.cfg.sysid, stamp_ns=stamp, seq=self.seq, tick=tick, st=st, tau_u_n=tau_u,
                                tau_r_nm=tau_r, compute_ns=time.monotonic_ns() - t0, leader_age_s=leader_age,
                                state_age_s=state_age, mode=int(self.vehicle.mode), failsafe=self.role.failsafe,
                                overruns=self.pacer.overruns, out=self._msgs[1])
        status_data = status.SerializeToString()
        if plan is not None:
            self.zenoh.publish_status(status_data)
        self.tick_log.record(stamp, state_tick, self.seq, (status, status_data), (own_msg, own_data), plan, cmd)
        self.ready.after_command(1.0 / self.cfg.rate_hz, tau_u, own)
        telem = self.ready.telemetry(own_msg, self._boot_ms(own_msg), state_age, tau_u, not self.rec.closed)
        if st is not None:
            telem.dist_err_m = st.dist_m - plan.geometry.dist_m
            telem.angle_err_rad = math.remainder(st.angle_rad - plan.geometry.angle_rad, 2 * math.pi)
        self.vehicle.tick(now, telem)
        if self.lockstep and own_msg is not None:
            self.vehicle.system_time(own_msg.stamp_ns // 1_000_000)  # the watermark for vessels following this one
            self.link.release()  # the tick's telemetry, the watermark last, is out
            if not self.role.commands:  # the relay: acknowledge the tick, its telemetry is out
                self.zenoh.publish_cmd(command_message(self.cfg.sysid, stamp, self.seq, state_tick, 0.0, 0.0,
                                                       CommandMode.COMMAND_MODE_MANUAL, epoch=self.epoch,
                                                       out=self._msgs[0]).SerializeToString())

    def close(self) -> None:
        self.stop.set()
        self.link.close()
        close_recorder(self.rec, self.store, {"rejected_state": self.own_input.rejected, "overruns": self.pacer.overruns,
                                              "unsigned_refused": self.counters["unsigned_refused"], **self.counters})
        self.zenoh.close()
        log.info("stopped")
