"""The interface every role implements, and station keeping, which several share."""

from __future__ import annotations

import math
from typing import NamedTuple, Protocol

from autopilot.control import Geometry, VesselState
from autopilot.msgs import CommandMode

NO_SLOT = Geometry(0.0, 0.0)  # track the target with the control point itself


class Plan(NamedTuple):
    """One tick's decision: what the controller tracks (None: do not run it), in which slot,
    and the mode written into the ActuatorCommand."""

    target: VesselState | None
    geometry: Geometry
    mode: CommandMode


class Role(Protocol):
    liveliness: str  # zenoh liveliness name: "autopilot" (the lockstep plant waits for it) or "virtual-leader"
    commands: bool  # runs the controller and publishes usv/<id>/cmd (records cmd and target too)
    tracks_leader: bool  # reads FOLL_SYSID's telemetry (leader_input.py)
    failsafe: bool  # in a failsafe now (HEARTBEAT state CRITICAL)

    def plan(self, now_s: float, own: VesselState | None, leader: VesselState | None) -> Plan: ...


class HoldPoint:
    """Station keeping: a stationary target where the control point was when the hold began."""

    def __init__(self) -> None:
        self.point: VesselState | None = None

    def target(self, own: VesselState | None, offset_m: float) -> VesselState | None:
        if own is None:
            return None
        if self.point is None:
            self.point = VesselState(own.x_m + offset_m * math.cos(own.psi_rad),
                                     own.y_m + offset_m * math.sin(own.psi_rad), own.psi_rad, 0.0, 0.0, 0.0)
        return self.point

    def clear(self) -> None:
        self.point = None
