"""What a vessel needs besides its loop to look and behave like a vehicle to a GCS: the vehicle
fitted to its role (modes, disarm, mission), the pre-arm checks and arm_on_start (prearm.py), the
battery source (battery.py) and the per-tick telemetry snapshot (GPS fix, sensor bits, throttle).

The process (process.py) calls ``before_plan()`` at the start of each tick (arm_on_start arms at
the first tick the checks pass), ``after_command(...)`` once the tick's command is known, and
``telemetry(...)`` for the vehicle's streams.

The own-state source is watched (``source_lost``): when the plant's liveliness token goes away
(``plant_alive(False)``, from zenoh) or a state that was fresh gets older than FS_STATE_TMO_S,
the GCS is told at once — STATUSTEXT CRITICAL, HEARTBEAT MAV_STATE_CRITICAL, GPS_RAW_INT NO_FIX
— and GLOBAL_POSITION_INT stops (a frozen position is never broadcast as live: a virtual
leader's followers then see their leader lost, not a leader standing still). Back: one INFO.
A plant that says it stopped cleanly (usv/<id>/plant/stopped: its run is over, or Ctrl-C) is
told at INFO and is no failsafe; the position stops all the same.
"""

from __future__ import annotations

import logging
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.battery import make_battery
from autopilot.config import AutopilotConfig, Pacing, Role
from autopilot.geodesy import GeoOrigin
from autopilot.mavlink_mission import MissionProtocol
from autopilot.mavlink_vehicle import MavlinkVehicle
from autopilot.mission import Mission
from autopilot.param_store import ParamStore
from autopilot.prearm import PreArm
from autopilot.records import telemetry
from autopilot.roles import MissionFlight

log = logging.getLogger("usv-autopilot")
FIX_NONE, GPS_NONE = 1, 0  # GPS_FIX_TYPE_NO_FIX (stale own state), GPS_FIX_TYPE_NO_GPS (never one)


def make_mission(cfg: AutopilotConfig, vehicle: MavlinkVehicle, store: ParamStore, counters,
                 origin: GeoOrigin) -> MissionFlight | None:
    """A leader's mission: stored in mission_file, spoken by the vehicle, flown by the role."""
    if cfg.role is not Role.LEADER:
        return None
    mission = Mission(cfg.mission_file)
    for e in mission.load_errors:
        log.warning("%s", e)
    v = vehicle
    v.mission = MissionProtocol(mission, v.enc, v.send, v.statustext, counters, lambda: v.home)
    return MissionFlight(v.mission, origin, store)


class Readiness:
    def __init__(self, cfg: AutopilotConfig, store: ParamStore, vehicle: MavlinkVehicle, role, own_input,
                 leader_input, clock: Callable[[], float], now: Callable[[], float]) -> None:
        """Fit the vehicle to the role: its modes, disarm allowed or not; disarmed at start
        (arm_on_start: at the first tick the pre-arm checks pass), except the virtual leader,
        which always moves."""
        self.cfg, self.store, self.vehicle, self.role = cfg, store, vehicle, role
        self._own, self._leader, self._clock, self._now = own_input, leader_input, clock, now
        v = vehicle
        v.mode, v.modes, v.can_disarm, v.armed = role.initial_mode, role.modes, role.can_disarm, not role.can_disarm
        self.battery = make_battery(store)
        self.prearm = PreArm(cfg.sysid, store, own_age_s=self._own_age_s,
                             leader_fresh=self._leader_fresh if role.tracks_leader else None,
                             battery=lambda: self.battery.reading() if self.battery else None,
                             load_errors=store.load_errors)
        v.prearm = self.prearm.failures
        self._auto_arm = cfg.arm_on_start and not v.armed
        self._plant_gone = False  # the plant's liveliness token went away
        self._plant_stopped = False  # ... after it said it stops cleanly
        self._was_fresh = False  # the own state has been fresh at least once
        self._lost = False  # the own-state source counts as lost (announced once)

    @property
    def source_lost(self) -> bool:
        """Lost, and not by a clean stop: a failsafe for the heartbeat."""
        return self._lost and not self._plant_stopped

    def plant_alive(self, state: str) -> None:
        """zenoh thread: the plant for this hull is "alive", "stopped" (cleanly) or "gone"."""
        if state == "alive":
            self._plant_gone = self._plant_stopped = False
        elif state == "stopped":
            self._plant_stopped = True
        else:
            self._plant_gone = True
            self._announce_lost("plant lost: no own state source")

    def _announce_lost(self, why: str) -> None:
        if not self._lost:
            self._lost = True
            if self._plant_stopped:
                log.info("plant stopped: no own state")
                self.vehicle.statustext("plant stopped: no own state")
            else:
                log.warning("%s", why)
                self.vehicle.statustext(why, mav.MAV_SEVERITY_CRITICAL)

    def _watch_source(self, fresh: bool) -> bool:
        """The tick's own-state freshness -> whether the source counts as lost now."""
        if fresh and not self._plant_gone:
            if self._lost:
                self._lost = False
                self.vehicle.statustext("own state back")
            self._was_fresh = True
        elif self._was_fresh and not fresh:
            self._announce_lost("own state lost: state source silent")
        return self._lost

    def _own_age_s(self) -> float:
        own, rx = self._own.latest()
        if own is None:
            return float("inf")
        return 0.0 if self.cfg.pacing is Pacing.LOCKSTEP else self._clock() - rx

    def _leader_fresh(self) -> bool:
        return self._leader.snapshot(self._now())[0] is not None

    def recording_failed(self, why: str) -> None:
        """The MCAP recorder stopped (disk full or read-only): control goes on, the GCS is told."""
        self.vehicle.statustext(f"recording stopped: {why}"[:50], mav.MAV_SEVERITY_ERROR)

    def on_param_change(self, name: str) -> None:
        if name == "BATT_MONITOR":
            self.battery = make_battery(self.store)

    def before_plan(self) -> None:
        if self._auto_arm and not self.prearm.failures():
            self._auto_arm = False
            self.vehicle.arm(True)

    def after_command(self, dt_s: float, tau_u_n: float, own) -> None:
        if self.battery is not None:
            self.battery.update(dt_s, tau_u_n, own.u_ms if own else 0.0)

    def _prearm_ok(self) -> bool:
        return not self.prearm.failures()

    def telemetry(self, own_msg, boot_ms: int, state_age_s: float, tau_u_n: float, logging_ok: bool):
        t = telemetry(own_msg, boot_ms, self.role.failsafe)
        fresh = own_msg is not None and state_age_s <= self.store.get("FS_STATE_TMO_S")
        lost = self._watch_source(fresh)
        fresh = fresh and not lost
        t.failsafe = t.failsafe or self.source_lost
        t.fix_type = self.cfg.fix_type.mavlink if fresh else (FIX_NONE if own_msg is not None else GPS_NONE)
        t.commands, t.armed, t.logging_ok = self.role.commands, self.vehicle.armed, logging_ok
        t.throttle_pct = 100.0 * abs(tau_u_n) / self.store.get("TAU_U_MAX_N")
        t.prearm_check = self._prearm_ok
        t.battery = self.battery.reading() if self.battery is not None else None
        return t
