"""Leader: flies its mission or LEAD_PATH on its own hull in AUTO; its control point tracks the
path's moving point.

Modes: AUTO (at start) -> the uploaded mission (mission_flight.py) when there is one, else
LEAD_PATH (line, circle, or the vessel file's waypoints); MANUAL -> no control; HOLD (or no own
state) -> station keeping at the control point where the hold began; FOLLOW is not a leader's
mode (refused). Disarmed -> zero command.
Every entry into AUTO (from another mode, on arming) starts the path from where the control
point is then: a mission resumes at its current item, LEAD_PATH starts afresh; so do changes of
LEAD_PATH, LEAD_SPEED_MS, LEAD_HDG_DEG, LEAD_RADIUS_M, LEAD_TURN, a new mission, and a current
item set by the GCS (the flight goes there from where the boat is). A mission
whose last waypoint is passed is complete: the leader switches to HOLD there.
"""

from __future__ import annotations

import logging
import math

from autopilot.control import VesselState
from autopilot.mavlink_vehicle import MavlinkVehicle
from autopilot.msgs import CommandMode
from autopilot.param_store import LeaderPath, ParamStore
from autopilot.paths import Circle, StraightLine, Waypoints
from autopilot.vehicle_modes import Mode

from .base import NO_SLOT, HoldPoint, Plan
from .mission_flight import MissionFlight

log = logging.getLogger("usv-autopilot")
PATH_PARAMS = ("LEAD_PATH", "LEAD_SPEED_MS", "LEAD_HDG_DEG", "LEAD_RADIUS_M", "LEAD_TURN")


class LeaderRole:
    liveliness = "autopilot"
    commands = True
    tracks_leader = False
    failsafe = False
    modes = frozenset({Mode.MANUAL, Mode.HOLD, Mode.AUTO})
    initial_mode = Mode.AUTO
    can_disarm = True

    def __init__(self, store: ParamStore, vehicle: MavlinkVehicle, waypoints=(),
                 flight: MissionFlight | None = None) -> None:
        self._store = store
        self._vehicle = vehicle
        self._waypoints = tuple(waypoints)
        self._flight = flight
        self.hold = HoldPoint()
        self._path = None
        self._path_key = None
        self._path_t0 = 0.0
        self._in_auto = False  # the previous tick flew AUTO

    def plan(self, now_s: float, own: VesselState | None, leader: VesselState | None) -> Plan:
        self.hold.start_tick()
        mode = self._vehicle.mode
        flying = mode is Mode.AUTO and own is not None and self._vehicle.armed
        if not flying and self._in_auto and self._flight is not None:
            self._flight.pause()
        entering, self._in_auto = flying and not self._in_auto, flying
        if mode is Mode.MANUAL:
            return Plan(None, NO_SLOT, CommandMode.COMMAND_MODE_MANUAL)
        if not self._vehicle.armed:
            return Plan(None, NO_SLOT, CommandMode.COMMAND_MODE_STOP)
        if not flying:
            return self._hold(own)
        target = self._auto(now_s, own, entering)
        if target is None:  # mission complete, or it cannot be flown: hold here
            self._in_auto = False
            self._vehicle.set_mode(int(Mode.HOLD))
            return self._hold(own)
        return Plan(target, NO_SLOT, CommandMode.COMMAND_MODE_FORMATION)

    def _hold(self, own: VesselState | None) -> Plan:
        return Plan(self.hold.target(own, self._store.get("CP_OFFSET_M")), NO_SLOT, CommandMode.COMMAND_MODE_HOLD)

    def _cp(self, own: VesselState) -> tuple[float, float]:
        d = self._store.get("CP_OFFSET_M")
        return own.x_m + d * math.cos(own.psi_rad), own.y_m + d * math.sin(own.psi_rad)

    def _auto(self, now_s: float, own: VesselState, entering: bool) -> VesselState | None:
        f = self._flight
        key = tuple(self._store.get(n) for n in PATH_PARAMS)
        if f is not None and f.has_mission:
            if entering or f.stale or key != self._path_key:
                self._path_key = key
                why = f.start(now_s, self._cp(own))
                if why is not None:
                    self._vehicle.statustext(f"mission cannot be flown: {why}"[:50], 4)
                    return None
            target = f.target(now_s)
            if target is None:
                self._vehicle.statustext("mission complete")
            return target
        if entering or self._path_key != key or self._path is None:  # (re)start the path from here
            self._path = self._new_path(own, key)
            self._path_key, self._path_t0 = key, now_s
        return VesselState(*self._path.state(now_s - self._path_t0))

    def _new_path(self, own: VesselState, key: tuple):
        x0, y0 = self._cp(own)
        kind, speed, hdg, radius, turn = key
        psi = math.radians(hdg)
        if kind == LeaderPath.WAYPOINTS and len(self._waypoints) >= 2 and speed > 0:
            return Waypoints(((x0, y0), *self._waypoints), speed, radius)  # control point -> first waypoint -> ...
        if kind == LeaderPath.CIRCLE:
            return Circle(x0, y0, psi, speed, radius, turn or 1)
        if kind == LeaderPath.WAYPOINTS:
            log.warning("LEAD_PATH = waypoints but the vessel file has fewer than 2: flying a line")
        return StraightLine(x0, y0, psi, speed)
