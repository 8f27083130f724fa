"""What the vessel does, one module per role, behind one interface (``base.Role``):

    follower.py  FollowerRole   tracks FOLL_SYSID's telemetry in its slot; leader-lost failsafe
    leader.py    LeaderRole     flies its mission (mission_flight.py) or LEAD_PATH on its own hull
    relay.py     RelayRole      virtual leader: relays a kinematic vessel of the plant, commands nothing

Each role answers, per tick, what it tracks and in which command mode (``Plan``); whether it
commands the hull at all (``commands``) decides what the loop publishes and records; which
modes it flies (``modes``) and whether it can be disarmed (``can_disarm``) decide what the
vehicle accepts.
"""

from autopilot.config import Role as RoleName

from .base import HoldPoint, Plan, Role
from .follower import FollowerRole
from .leader import LeaderRole
from .mission_flight import MissionFlight
from .relay import RelayRole


def make_role(name: RoleName, store, vehicle, leader_input, waypoints=(), flight: MissionFlight | None = None) -> Role:
    if name is RoleName.FOLLOWER:
        return FollowerRole(store, vehicle, leader_input)
    if name is RoleName.LEADER:
        return LeaderRole(store, vehicle, waypoints, flight)
    return RelayRole()


__all__ = ["FollowerRole", "HoldPoint", "LeaderRole", "MissionFlight", "Plan", "RelayRole", "Role", "make_role"]
