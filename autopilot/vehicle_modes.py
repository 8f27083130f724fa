"""The vessel's modes, numbered and named as ArduRover numbers them (the vehicle is declared
ArduPilot-compatible: HEARTBEAT autopilot MAV_AUTOPILOT_ARDUPILOTMEGA, type MAV_TYPE_SURFACE_BOAT).

Why ArduRover numbers: QGroundControl's ArduRoverFirmwarePlugin, MAVSDK
(``to_flight_mode_from_ardupilot_rover_mode``) and MAVProxy / pymavlink (``mode_mapping_rover``)
all name these numbers without any configuration, so every GCS shows and sets the mode by name.

    MANUAL 0   no control (zero command)
    HOLD   4   station keeping at the control point where HOLD was entered
    FOLLOW 6   the formation controller on FOLL_SYSID (follower)
    AUTO  10   the leader flies its uploaded mission, or LEAD_PATH when there is none (leader);
               the virtual leader is always AUTO (the plant moves it along its scenario path)

Every other ArduRover mode is known by name so a request for it is answered
MAV_RESULT_UNSUPPORTED with a STATUSTEXT naming it (never a silent different mode); a number
ArduRover does not define is MAV_RESULT_DENIED (an invalid parameter).
"""

from __future__ import annotations

import enum


class Mode(enum.IntEnum):
    MANUAL = 0
    HOLD = 4
    FOLLOW = 6  # the formation controller
    AUTO = 10  # leader: mission / LEAD_PATH; virtual leader: the plant's path


# ArduRover's mode numbers (Rover/mode.h): the ones we do not fly are refused by name.
ARDUROVER_MODE_NAMES: dict[int, str] = {
    0: "MANUAL", 1: "ACRO", 3: "STEERING", 4: "HOLD", 5: "LOITER", 6: "FOLLOW", 7: "SIMPLE", 8: "DOCK",
    9: "CIRCLE", 10: "AUTO", 11: "RTL", 12: "SMART_RTL", 15: "GUIDED", 16: "INITIALISING",
}


def mode_name(number: int) -> str:
    return ARDUROVER_MODE_NAMES.get(number, f"mode {number}")
