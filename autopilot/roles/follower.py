"""Follower: keeps its slot (FORM_DIST_M, FORM_ANG_DEG) on FOLL_SYSID's telemetry.

Modes: MANUAL -> no control; HOLD (or no own state) -> station keeping at the control point
where the hold began (a new point on every entry); FOLLOW -> the leader estimate; AUTO is not a
follower's mode (refused). Disarmed -> zero command (STOP), and no failsafe alarms.
Before the first leader estimate since start: zero command (STOP) and an INFO "waiting for
leader", no failsafe (nothing was lost). Leader older than FS_LEAD_TMO_S after that ->
failsafe FS_LEAD_ACT (STATUSTEXT CRITICAL once): hold, stop, or continue on the last leader
motion for FS_GRACE_S then hold; the formation resumes by itself when fixes come back
("leader back").
"""

from __future__ import annotations

import logging
import math

from pymavlink.dialects.v20 import common as mav

from autopilot.control import Geometry, VesselState
from autopilot.leader_input import LeaderInput
from autopilot.mavlink_vehicle import MavlinkVehicle
from autopilot.msgs import CommandMode
from autopilot.param_store import LeaderLostAction, ParamStore
from autopilot.vehicle_modes import Mode

from .base import NO_SLOT, HoldPoint, Plan

log = logging.getLogger("usv-autopilot")


class FollowerRole:
    liveliness = "autopilot"
    commands = True
    tracks_leader = True
    modes = frozenset({Mode.MANUAL, Mode.HOLD, Mode.FOLLOW})
    initial_mode = Mode.FOLLOW
    can_disarm = True

    def __init__(self, store: ParamStore, vehicle: MavlinkVehicle, leader: LeaderInput) -> None:
        self._store = store
        self._vehicle = vehicle
        self._leader = leader
        self.hold = HoldPoint()
        self.failsafe = False
        self._failsafe_since_s: float | None = None
        self._waiting = True  # no leader estimate yet since start
        self._announced_waiting = False

    def plan(self, now_s: float, own: VesselState | None, leader: VesselState | None) -> Plan:
        self.hold.start_tick()
        geom = Geometry(self._store.get("FORM_DIST_M"), math.radians(self._store.get("FORM_ANG_DEG")))
        mode = self._vehicle.mode
        for text in self._leader.take_notices():
            self._vehicle.statustext(text, mav.MAV_SEVERITY_WARNING)
        if leader is not None:
            self._leader_heard(leader)
        elif self._waiting and not self._announced_waiting:
            self._announced_waiting = True
            self._vehicle.statustext(f"waiting for leader (sysid {self._store.get('FOLL_SYSID')})")
        if mode is Mode.MANUAL:
            return Plan(None, geom, CommandMode.COMMAND_MODE_MANUAL)
        if not self._vehicle.armed:
            self._end_failsafe("failsafe cleared: disarmed")
            return Plan(None, geom, CommandMode.COMMAND_MODE_STOP)
        if mode is Mode.HOLD or own is None:
            return self._hold(own)
        if leader is not None:
            return Plan(leader, geom, CommandMode.COMMAND_MODE_FORMATION)
        if self._waiting:
            return Plan(None, geom, CommandMode.COMMAND_MODE_STOP)
        return self._leader_lost(now_s, own, geom)

    def _leader_heard(self, leader: VesselState) -> None:
        if self._waiting:
            self._waiting = False
            self._vehicle.statustext("leader heard: formation can start")
            log.info("leader heard")
        self._end_failsafe("leader back: formation resumed")

    def _end_failsafe(self, text: str) -> None:
        if self.failsafe:
            self.failsafe = False
            self._vehicle.statustext(text)
            log.info("%s", text)

    def _leader_lost(self, now_s: float, own: VesselState, geom: Geometry) -> Plan:
        act = LeaderLostAction(self._store.get("FS_LEAD_ACT"))
        if not self.failsafe:
            self.failsafe = True
            self._failsafe_since_s = now_s
            self._vehicle.statustext(f"FAILSAFE leader lost: {act.name}", mav.MAV_SEVERITY_CRITICAL)
            log.warning("leader lost: %s", act.name)
        if act is LeaderLostAction.STOP:
            return Plan(None, geom, CommandMode.COMMAND_MODE_STOP)
        if act is LeaderLostAction.CONTINUE and now_s - self._failsafe_since_s <= self._store.get("FS_GRACE_S"):
            target = self._leader.last_motion(now_s)  # None after a FOLL_SYSID change: nothing to continue on
            if target is not None:
                return Plan(target, geom, CommandMode.COMMAND_MODE_FORMATION)
        return self._hold(own)

    def _hold(self, own: VesselState | None) -> Plan:
        return Plan(self.hold.target(own, self._store.get("CP_OFFSET_M")), NO_SLOT, CommandMode.COMMAND_MODE_HOLD)
