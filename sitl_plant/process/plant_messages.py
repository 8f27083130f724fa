"""The plant's messages out, one of each kind per vessel, refilled every tick. Pure: no I/O.

Every physics tick the plant records each vessel's state, applied command and loads, and it
publishes the states at ``state_rate_hz``. Built anew, that was three schema objects a vessel a
tick, from numpy one element at a time, with a protobuf enum looked up per vessel: for 51 vessels
1.24 ms a tick against 0.28 ms for the hulls' RK4 step itself, and 0.47 ms refilled, of which the
states' geodesy (to_geodetic, 5 us a vessel) was most (tests/benchmarks/run.py --only plant,
"plant messages of a tick"); ``fill_states`` now converts a fleet's positions at once
(geodesy.py to_geodetic_many: 1 001 vessels 5.6 -> 0.7 ms, the same bits). Here each message is made once and every one of its fields is set
at every fill, so a message carries nothing over from the tick before (tests/test_plant_core.py);
the numbers leave numpy once a tick (``tolist``).

A filled message is valid until the next fill of its kind: the plant serializes, publishes and
records it within the tick. ``states`` and ``measured`` are separate sets (the truth is recorded
beside what the autopilots are told when [impairments.own_state] is on).
"""

from __future__ import annotations

import math

from autopilot.geodesy import GeoOrigin
from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, CommandMode, EnvironmentLoads, VesselState

_STOP, _FORMATION = CommandMode.COMMAND_MODE_STOP, CommandMode.COMMAND_MODE_FORMATION
TWO_PI = 2.0 * math.pi


def fill_state(m: VesselState, vid: int, stamp_ns: int, seq: int, tick: int, xs, lat_deg: float, lon_deg: float,
               kinematic: bool) -> VesselState:
    """``xs``: (x_n, y_e, psi, u, v, r) as floats, psi wrapped to (-pi, pi]; lat, lon of (x_n, y_e)."""
    x, y = xs[0], xs[1]
    m.schema_version, m.vessel_id, m.stamp_ns, m.seq, m.tick = SCHEMA_VERSION, vid, stamp_ns, seq, tick
    m.x_n_m, m.y_e_m, m.psi_rad, m.u_ms, m.v_ms, m.r_rads = x, y, math.remainder(xs[2], TWO_PI), xs[3], xs[4], xs[5]
    m.lat_deg, m.lon_deg, m.kinematic = lat_deg, lon_deg, kinematic
    return m


def fill_states(msgs: dict[int, VesselState], ids: list[int], stamp_ns: int, seq: int, tick: int, xs: list,
                origin: GeoOrigin, kinematic: bool) -> list[VesselState]:
    """fill_state of each vessel ``ids[i]`` at ``xs[i]``, the geodesy of all of them at once."""
    lat, lon = origin.to_geodetic_many([s[0] for s in xs], [s[1] for s in xs])
    return [fill_state(msgs[vid], vid, stamp_ns, seq, tick, s, la, lo, kinematic)
            for vid, s, la, lo in zip(ids, xs, lat, lon)]


class PlantMessages:
    def __init__(self, kinematic_ids: list[int], ids: list[int]) -> None:
        self.ids = ids
        self.states = {vid: VesselState() for vid in [*kinematic_ids, *ids]}  # the truth
        self.measured = {vid: VesselState() for vid in ids}  # what the own-state sensor tells
        self._applied = [ActuatorCommand() for _ in ids]
        self._held = [ActuatorCommand() for _ in ids]
        self._loads = [EnvironmentLoads() for _ in ids]

    def commands(self, stamp_ns: int, tau, seqs: list[int], state_ticks: list[int],
                 stale: list[bool] | None) -> list[ActuatorCommand]:
        """The commands ``tau`` (n, 2): with ``stale``, the applied ones, each with its mode (STOP
        when stale, else FORMATION); without, the held ones, which carry none."""
        out = self._held if stale is None else self._applied
        for i, (m, vid, (tu, tr), seq, st) in enumerate(zip(out, self.ids, tau.tolist(), seqs, state_ticks)):
            m.schema_version, m.vessel_id, m.stamp_ns = SCHEMA_VERSION, vid, stamp_ns
            m.seq, m.state_tick = seq if seq > 0 else 0, st if st > 0 else 0
            m.tau_u_n, m.tau_r_nm = tu, tr
            if stale is not None:
                m.mode = _STOP if stale[i] else _FORMATION
        return out

    def loads(self, stamp_ns: int, w) -> list[EnvironmentLoads]:
        """``w`` (n, 3): surge, sway, yaw loads."""
        for m, vid, (du, dv, dr) in zip(self._loads, self.ids, w.tolist()):
            m.schema_version, m.vessel_id, m.stamp_ns, m.d_u_n, m.d_v_n, m.d_r_nm = SCHEMA_VERSION, vid, stamp_ns, du, dv, dr
        return self._loads
