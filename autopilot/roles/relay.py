"""Virtual leader: relays a kinematic vessel of the plant (usv/<id>/state) as a MAVLink vehicle.

It broadcasts the relayed position (GLOBAL_POSITION_INT, ATTITUDE) for the followers and the GCS,
records what it relayed with the loop timing, and commands nothing: the plant moves it along
the scenario's path. So it is always armed and in AUTO, and it refuses what it cannot honour:
any other mode (HOLD, MANUAL, ...) and disarming are answered MAV_RESULT_UNSUPPORTED with a
STATUSTEXT, it flies no missions (uploads: MAV_MISSION_UNSUPPORTED).
"""

from __future__ import annotations

from autopilot.control import VesselState
from autopilot.msgs import CommandMode
from autopilot.vehicle_modes import Mode

from .base import NO_SLOT, Plan


class RelayRole:
    liveliness = "virtual-leader"  # not an "autopilot": the lockstep plant does not wait for it
    commands = False
    tracks_leader = False
    failsafe = False
    modes = frozenset({Mode.AUTO})
    initial_mode = Mode.AUTO
    can_disarm = False

    def plan(self, now_s: float, own: VesselState | None, leader: VesselState | None) -> Plan:
        return Plan(None, NO_SLOT, CommandMode.COMMAND_MODE_MANUAL)
