"""Leader: flies LEAD_PATH on its own hull; its control point tracks the path's moving point.

The path (line, circle, or the vessel file's waypoints) starts where the control point is, and
restarts from there whenever one of LEAD_PATH, LEAD_SPEED_MS, LEAD_HDG_DEG, LEAD_RADIUS_M,
LEAD_TURN changes. MANUAL -> no control; HOLD (or no own state) -> station keeping.
"""

from __future__ import annotations

import logging
import math

from autopilot.control import VesselState
from autopilot.mavlink_vehicle import MavlinkVehicle, Mode
from autopilot.msgs import CommandMode
from autopilot.param_store import LeaderPath, ParamStore
from autopilot.paths import Circle, StraightLine, Waypoints

from .base import NO_SLOT, HoldPoint, Plan

log = logging.getLogger("usv-autopilot")
PATH_PARAMS = ("LEAD_PATH", "LEAD_SPEED_MS", "LEAD_HDG_DEG", "LEAD_RADIUS_M", "LEAD_TURN")


class LeaderRole:
    liveliness = "autopilot"
    commands = True
    tracks_leader = False
    failsafe = False

    def __init__(self, store: ParamStore, vehicle: MavlinkVehicle, waypoints=()) -> None:
        self._store = store
        self._vehicle = vehicle
        self._waypoints = tuple(waypoints)
        self.hold = HoldPoint()
        self._path = None
        self._path_key = None
        self._path_t0 = 0.0

    def plan(self, now_s: float, own: VesselState | None, leader: VesselState | None) -> Plan:
        mode = self._vehicle.mode
        if own is None or mode is not Mode.FOLLOW:
            if mode is Mode.MANUAL:
                return Plan(None, NO_SLOT, CommandMode.COMMAND_MODE_MANUAL)
            return Plan(self.hold.target(own, self._store.get("CP_OFFSET_M")), NO_SLOT, CommandMode.COMMAND_MODE_HOLD)
        key = tuple(self._store.get(n) for n in PATH_PARAMS)
        if self._path_key != key:  # (re)start the path from here when a parameter changes
            self._path = self._new_path(own, key)
            self._path_key, self._path_t0 = key, now_s
        self.hold.clear()
        return Plan(VesselState(*self._path.state(now_s - self._path_t0)), NO_SLOT, CommandMode.COMMAND_MODE_FORMATION)

    def _new_path(self, own: VesselState, key: tuple):
        d = self._store.get("CP_OFFSET_M")
        x0, y0 = own.x_m + d * math.cos(own.psi_rad), own.y_m + d * math.sin(own.psi_rad)
        kind, speed, hdg, radius, turn = key
        psi = math.radians(hdg)
        if kind == LeaderPath.WAYPOINTS and len(self._waypoints) >= 2 and speed > 0:
            return Waypoints(((x0, y0), *self._waypoints), speed, radius)  # control point -> first waypoint -> ...
        if kind == LeaderPath.CIRCLE:
            return Circle(x0, y0, psi, speed, radius, turn or 1)
        if kind == LeaderPath.WAYPOINTS:
            log.warning("LEAD_PATH = waypoints but the vessel file has fewer than 2: flying a line")
        return StraightLine(x0, y0, psi, speed)
