"""The leader's flight through its uploaded mission (mission.py) in AUTO.

``start(now_s, cp)`` builds a paths.Waypoints path from the control point ``cp`` through the
waypoints from the current item on (local NED of the vessel's geodetic origin), at
LEAD_SPEED_MS with LEAD_RADIUS_M turns. ``target(now_s)`` is the path's point at now; as the
path passes each waypoint (mission.arrival_times_s) the item is reported reached
(MISSION_ITEM_REACHED) and the next becomes current (MISSION_CURRENT). After the last one the
mission is complete: ``target`` returns None and the leader holds there.
"""

from __future__ import annotations

from autopilot.control import VesselState
from autopilot.geodesy import GeoOrigin
from autopilot.mavlink_mission import MissionProtocol
from autopilot.mission import MissionState, arrival_times_s
from autopilot.param_store import ParamStore
from autopilot.paths import Waypoints


class MissionFlight:
    def __init__(self, protocol: MissionProtocol, origin: GeoOrigin, store: ParamStore) -> None:
        self.protocol = protocol
        self.mission = protocol.mission
        self._origin = origin
        self._store = store
        self._path: Waypoints | None = None
        self._arrivals: list[float] = []
        self._first_seq = 1
        self._t0 = 0.0
        self.version = -1  # the mission version the path was built from
        self._current_seen = 0  # mission.current as this flight last left it

    @property
    def has_mission(self) -> bool:
        return bool(self.mission.items)

    @property
    def stale(self) -> bool:
        """The path no longer matches the mission: new items, or the GCS moved the current item
        (MISSION_SET_CURRENT, DO_SET_MISSION_CURRENT, MISSION_START from an item)."""
        return self.version != self.mission.version or self.mission.current != self._current_seen

    def start(self, now_s: float, cp: tuple[float, float]) -> str | None:
        """Fly from ``cp`` through the waypoints from the current one; a reason when it cannot."""
        m = self.mission
        self.version = m.version
        if m.state is MissionState.COMPLETE or not 1 <= m.current <= len(m.items):
            m.current = 1
        speed, radius = self._store.get("LEAD_SPEED_MS"), self._store.get("LEAD_RADIUS_M")
        if speed <= 0.0:
            return "LEAD_SPEED_MS is 0"
        pts = [cp] + [self._origin.to_local(i.lat_deg, i.lon_deg) for i in m.items[m.current - 1:]]
        try:
            self._path = Waypoints(tuple(pts), speed, radius)
        except ValueError as exc:
            return f"{exc}"
        self._arrivals = arrival_times_s(pts, speed, radius)
        self._first_seq, self._t0, self._current_seen = m.current, now_s, m.current
        self.protocol.state_changed(MissionState.ACTIVE)
        return None

    def target(self, now_s: float) -> VesselState | None:
        """The path's point at now_s; None once the last waypoint is passed (mission complete)."""
        t = now_s - self._t0
        m = self.mission
        while m.state is MissionState.ACTIVE and m.current - self._first_seq < len(self._arrivals) \
                and t >= self._arrivals[m.current - self._first_seq]:
            seq = m.current
            if seq == len(m.items):
                m.state = MissionState.COMPLETE
            else:
                m.current = seq + 1
            self._current_seen = m.current
            self.protocol.reached(seq)
        if m.state is MissionState.COMPLETE:
            return None
        return VesselState(*self._path.state(t))

    def pause(self) -> None:
        if self.mission.state is MissionState.ACTIVE:
            self.protocol.state_changed(MissionState.PAUSED)
