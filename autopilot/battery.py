"""The vessel's battery as the autopilot reports it (BATTERY_STATUS, SYS_STATUS): one reading per
tick from a ``BatterySource``, chosen by BATT_MONITOR.

The seam: a source is anything with ``update(dt_s, tau_u_n, u_ms)`` (called
once per loop tick with what was commanded and the own state) and ``reading()`` (a
``BatteryReading``, or None when it knows nothing). In SITL it is ``SimulatedBattery`` below
(BATT_MONITOR = sim). On a boat the battery management system belongs to the boat's drivers,
which would publish it next to usv/<id>/state (a ``usv/<id>/battery`` payload decoded into a
``BatteryReading``); that source is not written yet, so an onboard vessel runs with
BATT_MONITOR = none and reports no battery at all rather than a made-up one.

SimulatedBattery: a documented simple model, parameters in the one table (BATT_*).
    electrical power   P = BATT_HOTEL_KW + |tau_u u| / BATT_PROP_EFF     [W]
                       (surge thrust power only: the yaw moment of a rudder or differential
                       thrust costs no modelled power)
    open-circuit       V_oc = V_empty + (V_full - V_empty) * soc,  soc = E / E_cap
    terminal           V = V_oc - I R,  with P = V I  ->  I = (V_oc - sqrt(V_oc^2 - 4 R P)) / (2 R)
                       (if 4 R P > V_oc^2 the pack delivers its maximum power, I = V_oc / (2 R))
    energy             dE/dt = -V_oc I   (the I^2 R loss included)
    time remaining     E / P_avg, P_avg the power low-passed over POWER_AVG_TAU_S = 60 s
It starts full (the swarm's SITL starts on a charged pack).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.param_store import BatteryMonitor, ParamStore

POWER_AVG_TAU_S = 60.0  # low-pass of the power for "time remaining"


@dataclass(frozen=True)
class BatteryReading:
    voltage_v: float
    current_a: float
    remaining_pct: float  # 0..100
    consumed_ah: float
    consumed_j: float
    time_remaining_s: float  # inf when no power is drawn
    low: bool  # below BATT_LOW_PCT


class SimulatedBattery:
    def __init__(self, store: ParamStore) -> None:
        self._store = store
        self.energy_j = self._capacity_j()
        self.consumed_ah = 0.0
        self.consumed_j = 0.0
        self._voltage_v = self._open_circuit_v()
        self._current_a = 0.0
        self._power_avg_w = self._store.get("BATT_HOTEL_KW") * 1e3

    def _capacity_j(self) -> float:
        return self._store.get("BATT_CAP_KWH") * 3.6e6

    def _open_circuit_v(self) -> float:
        soc = min(max(self.energy_j / self._capacity_j(), 0.0), 1.0)
        lo, hi = self._store.get("BATT_V_EMPTY"), self._store.get("BATT_V_FULL")
        return lo + (hi - lo) * soc

    def update(self, dt_s: float, tau_u_n: float, u_ms: float) -> None:
        s = self._store
        p_w = s.get("BATT_HOTEL_KW") * 1e3 + abs(tau_u_n * u_ms) / s.get("BATT_PROP_EFF")
        v_oc, r_ohm = self._open_circuit_v(), s.get("BATT_R_OHM")
        disc = v_oc * v_oc - 4.0 * r_ohm * p_w
        if r_ohm <= 0.0:
            i_a = p_w / v_oc
        elif disc < 0.0:  # more than the pack can deliver: its maximum-power point
            i_a = v_oc / (2.0 * r_ohm)
        else:
            i_a = (v_oc - math.sqrt(disc)) / (2.0 * r_ohm)
        if self.energy_j <= 0.0:
            i_a = 0.0  # empty: nothing more to give
        self._current_a, self._voltage_v = i_a, v_oc - i_a * r_ohm
        de = min(v_oc * i_a * dt_s, self.energy_j)
        self.energy_j -= de
        self.consumed_j += de
        self.consumed_ah += i_a * dt_s / 3600.0
        a = dt_s / (POWER_AVG_TAU_S + dt_s)
        self._power_avg_w += a * (self._voltage_v * i_a - self._power_avg_w)

    def reading(self) -> BatteryReading:
        pct = 100.0 * max(self.energy_j, 0.0) / self._capacity_j()
        t_left = self.energy_j / self._power_avg_w if self._power_avg_w > 1.0 else math.inf
        return BatteryReading(self._voltage_v, self._current_a, pct, self.consumed_ah, self.consumed_j, t_left,
                              pct < self._store.get("BATT_LOW_PCT"))


def make_battery(store: ParamStore) -> SimulatedBattery | None:
    """The source BATT_MONITOR names (None: no battery reported)."""
    return SimulatedBattery(store) if store.get("BATT_MONITOR") == BatteryMonitor.SIM else None
