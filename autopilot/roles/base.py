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
    modes: frozenset  # the vehicle_modes.Mode values this role flies (others: MAV_RESULT_UNSUPPORTED)
    initial_mode: object  # the mode at start
    can_disarm: bool  # False: a disarm request is refused (the virtual leader moves regardless)
    liveliness: str  # zenoh liveliness name: "autopilot" (the lockstep plant waits for it) or "virtual-leader"
    commands: bool  # runs the controller and publishes usv/<id>/cmd (records cmd and target too)
    tracks_leader: bool  # reads FOLL_SYSID's telemetry (leader_input.py)
    failsafe: bool  # in a failsafe now (HEARTBEAT state CRITICAL)

    def plan(self, now_s: float, own: VesselState | None, leader: VesselState | None) -> Plan: ...


class HoldPoint:
    """Station keeping: a stationary target at the control point where the hold was entered.

    A hold lasts as long as the role keeps holding, tick after tick: the role calls
    ``start_tick()`` first in every plan, and ``target()`` on each tick it holds. A tick that does
    not hold (another mode, the formation resumed, disarmed) ends the hold, so every entry into
    HOLD, from any mode or failsafe, takes a new point where the boat is then; never an old one.
    """

    def __init__(self) -> None:
        self.point: VesselState | None = None
        self._held = False  # target() was called since the last start_tick()

    def start_tick(self) -> None:
        if not self._held:
            self.point = None
        self._held = False

    def target(self, own: VesselState | None, offset_m: float) -> VesselState | None:
        self._held = True
        if self.point is None and own is not None:
            self.point = VesselState(own.x_m + offset_m * math.cos(own.psi_rad),
                                     own.y_m + offset_m * math.sin(own.psi_rad), own.psi_rad, 0.0, 0.0, 0.0)
        return self.point
