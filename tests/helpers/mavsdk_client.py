"""A scripted MAVSDK-Python client (the PyPI package, its bundled C++ library) for the interop
tests: connects to udpin://127.0.0.1:PORT, runs one scenario against the vessels it finds and
prints one JSON object with what it saw. Run in its own process so that a crash or a hang of the
library is bounded by the test's timeout.

    mavsdk_client.py PORT swarm    follower 2 / virtual leader 1: modes, params, health, arming, RTL
    mavsdk_client.py PORT mission  leader 2: mission upload, download, start, progress, clear
"""

import json
import math
import sys
import time

from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action, ActionError
from mavsdk.plugins.mission import Mission, MissionError, MissionItem, MissionPlan
from mavsdk.plugins.param import Param
from mavsdk.plugins.telemetry import Telemetry


def _system(sdk, sysid: int, timeout_s: float = 20.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        for s in sdk.get_systems():
            if s.get_system_id() == sysid and s.has_autopilot():
                return s
        time.sleep(0.2)
    raise SystemExit(f"no system {sysid}")


def _wait(cond, timeout_s: float, step_s: float = 0.2):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        v = cond()
        if v:
            return v
        time.sleep(step_s)
    return cond()


def _try(fn, *args) -> str:
    try:
        fn(*args)
        return "SUCCESS"
    except (ActionError, MissionError) as exc:
        return getattr(exc.result, "name", str(exc.result))


def swarm(sdk) -> dict:
    out = {}
    fol = _system(sdk, 2)
    tel, act, prm = Telemetry(fol), Action(fol), Param(fol)
    out["health_ok"] = bool(_wait(lambda: tel.health().is_global_position_ok and tel.health().is_home_position_ok, 20))
    h = tel.health()
    out["health"] = {"global": h.is_global_position_ok, "home": h.is_home_position_ok, "armable": h.is_armable}
    out["armed_at_start"] = bool(_wait(tel.armed, 20))
    out["mode_follow"] = tel.flight_mode().name
    out["autopilot"] = fol.autopilot_type().name
    out["gps_fix"] = getattr(tel.gps_info().fix_type, "name", str(tel.gps_info().fix_type))
    b = tel.battery()
    out["battery"] = {"v": b.voltage_v, "pct": b.remaining_percent}
    out["foll_sysid"] = prm.get_param_int("FOLL_SYSID")
    out["form_dist"] = prm.get_param_float("FORM_DIST_M")
    prm.set_param_int("FS_LEAD_ACT", 1)
    out["fs_lead_act"] = prm.get_param_int("FS_LEAD_ACT")
    prm.set_param_float("FORM_DIST_M", 6.5)
    out["form_dist_set"] = prm.get_param_float("FORM_DIST_M")
    out["hold"] = _try(act.hold)
    out["mode_after_hold"] = _wait(lambda: tel.flight_mode().name == "HOLD" and "HOLD", 5) or tel.flight_mode().name
    out["rtl"] = _try(act.return_to_launch)
    time.sleep(1.5)
    out["mode_after_rtl"] = tel.flight_mode().name
    out["land"] = _try(act.land)
    out["disarm"] = _try(act.disarm)
    out["armed_after_disarm"] = bool(_wait(lambda: not tel.armed(), 5)) and tel.armed()
    prm.set_param_int("FOLL_SYSID", 9)  # a leader nobody hears: the pre-arm check must refuse
    time.sleep(0.5)
    out["arm_no_leader"] = _try(act.arm)
    out["armed_after_refusal"] = tel.armed()
    prm.set_param_int("FOLL_SYSID", 1)
    time.sleep(1.0)
    out["arm"] = _try(act.arm)
    out["mission_upload_follower"] = _try(Mission(fol).upload_mission,
                                          MissionPlan([MissionItem(59.4371, 10.4791, 0.0, float("nan"), True)]))
    lead = _system(sdk, 1)
    la, lt = Action(lead), Telemetry(lead)
    out["relay_mode"] = _wait(lambda: lt.flight_mode().name != "UNKNOWN" and lt.flight_mode().name, 10)
    out["relay_hold"] = _try(la.hold)
    out["relay_disarm"] = _try(la.disarm)
    time.sleep(1.5)
    out["relay_mode_after"] = lt.flight_mode().name
    out["relay_armed_after"] = lt.armed()
    return out


def mission(sdk) -> dict:
    out = {}
    lead = _system(sdk, 2)
    tel, ms = Telemetry(lead), Mission(lead)
    _wait(lambda: tel.health().is_global_position_ok, 20)
    pos = tel.position()
    lat0, lon0 = pos.latitude_deg, pos.longitude_deg
    m_lat = 1.0 / 111_320.0
    m_lon = m_lat / math.cos(math.radians(lat0))
    pts = [(lat0 + 40 * m_lat, lon0 + 20 * m_lon), (lat0 + 40 * m_lat, lon0 + 80 * m_lon), (lat0, lon0 + 90 * m_lon)]
    out["sent"] = pts
    # ArduPilot numbering: item 0 is home. MAVSDK 4.1's Mission plugin neither adds nor strips it
    # for ArduPilot (as against a real ArduRover), so a MAVSDK user sends home first.
    items = [MissionItem(latitude_deg=a, longitude_deg=b, relative_altitude_m=0.0, speed_m_s=float("nan"),
                         is_fly_through=True) for a, b in [(lat0, lon0)] + pts]
    out["upload"] = _try(ms.upload_mission, MissionPlan(items))
    try:
        got = ms.download_mission()
        out["download"] = [(i.latitude_deg, i.longitude_deg) for i in got.mission_items]
    except MissionError as exc:
        out["download"] = str(exc.result)
    out["armed"] = bool(_wait(tel.armed, 20))
    out["start"] = _try(ms.start_mission)
    out["mode"] = _wait(lambda: tel.flight_mode().name == "MISSION" and "MISSION", 5) or tel.flight_mode().name
    prog = _wait(lambda: ms.mission_progress().current >= 2 and ms.mission_progress(), 60, 0.5)
    out["progress"] = [ms.mission_progress().current, ms.mission_progress().total] if prog else None
    out["clear"] = _try(ms.clear_mission)
    return out


def main() -> int:
    port, scenario = int(sys.argv[1]), sys.argv[2]
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
    out = {"swarm": swarm, "mission": mission}[scenario](sdk)
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
