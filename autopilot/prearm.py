"""Pre-arm checks: what must be true before the vessel may arm (MAV_CMD_COMPONENT_ARM_DISARM,
and vehicle.arm_on_start, which arms at the first tick they pass).

ARMING_CHECK selects them (1 all, 0 none, else a sum of bits; ArduPilot's numbering where the
meaning matches, so MAVProxy does not warn "Arming checks disabled" while they run):
    8      own position: the own state is fresh (age <= FS_STATE_TMO_S)       -> TEMPORARILY_REJECTED
    32     parameters: the param file loaded, finite actuator limits, a follower
           does not follow itself                                             -> FAILED
    256    battery: above BATT_LOW_PCT (with a battery source)                -> FAILED
    65536  leader (follower): a fresh leader fix                              -> TEMPORARILY_REJECTED
MAV_RESULT as the spec defines them: TEMPORARILY_REJECTED for what waiting fixes (data that will
come), FAILED for what must be fixed first. Each failure comes with its reason; the vehicle
sends them as STATUSTEXT "PreArm: <reason>".
"""

from __future__ import annotations

import math
from typing import Callable

from pymavlink.dialects.v20 import common as mav

from autopilot.param_store import (ARMING_CHECK_ALL, ARMING_CHECK_BATTERY, ARMING_CHECK_LEADER, ARMING_CHECK_PARAMS,
                                   ARMING_CHECK_POSITION, ParamStore)


class PreArm:
    def __init__(self, sysid: int, store: ParamStore, *, own_age_s: Callable[[], float],
                 leader_fresh: Callable[[], bool] | None, battery: Callable[[], object | None],
                 load_errors: list[str]) -> None:
        self.sysid = sysid
        self.store = store
        self._own_age_s = own_age_s
        self._leader_fresh = leader_fresh  # None: the role follows nobody
        self._battery = battery
        self.load_errors = load_errors

    def _enabled(self, bit: int) -> bool:
        mask = self.store.get("ARMING_CHECK")
        return bool(mask & ARMING_CHECK_ALL or mask & bit)

    def failures(self) -> list[tuple[int, str]]:
        out: list[tuple[int, str]] = []
        if self._enabled(ARMING_CHECK_POSITION):
            age = self._own_age_s()
            if not age <= self.store.get("FS_STATE_TMO_S"):
                out.append((mav.MAV_RESULT_TEMPORARILY_REJECTED,
                            "no own state yet" if math.isinf(age) else f"own state {age:.1f} s old"))
        if self._enabled(ARMING_CHECK_PARAMS):
            out += [(mav.MAV_RESULT_FAILED, why) for why in self._param_problems()]
        if self._enabled(ARMING_CHECK_BATTERY):
            b = self._battery()
            if b is not None and b.low:
                out.append((mav.MAV_RESULT_FAILED, f"battery low ({b.remaining_pct:.0f} %)"))
        if self._leader_fresh is not None and self._enabled(ARMING_CHECK_LEADER) and not self._leader_fresh():
            out.append((mav.MAV_RESULT_TEMPORARILY_REJECTED, f"no leader fix (sysid {self.store.get('FOLL_SYSID')})"))
        return out

    def _param_problems(self) -> list[str]:
        out = ["param file unreadable" if "unreadable" in e else "stored param refused" for e in self.load_errors[:1]]
        for name in ("TAU_U_MAX_N", "TAU_R_MAX_NM"):
            if not math.isfinite(self.store.get(name)):
                out.append(f"{name} unlimited")
        if self._leader_fresh is not None and self.store.get("FOLL_SYSID") == self.sysid:
            out.append("FOLL_SYSID is this vessel")
        return out
