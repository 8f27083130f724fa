"""The leader's mission: NAV_WAYPOINT items as uploaded, persisted like the parameters, and
where the flight through them stands.

Numbering is ArduPilot's (the vehicle is ArduPilot-compatible): mission item 0 is home (sent on
download, ignored on upload), waypoints are items 1..N. ``current`` is the item AUTO flies to
next (1..N; 0 without a mission). The items are stored atomically as JSON (temp file, fsync,
rename) in ``path``, so a restart keeps the mission (and a crash never leaves half of one);
a partial or refused upload never replaces the stored mission.

``arrival_times_s`` says when the leader's Waypoints path (paths.py) passes each waypoint: at
the middle of the turn that joins its two legs (the closest point of the path to it, at
R / cos(theta / 2) - R from it), and at the end of the last leg for the last waypoint.
"""

from __future__ import annotations

import enum
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

from autopilot.atomic_file import write_text_atomic
from autopilot.control.geometry import wrap_pi

MAX_ITEMS = 500


class MissionState(enum.IntEnum):  # MAVLink MISSION_STATE
    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


@dataclass(frozen=True)
class MissionItem:
    """One NAV_WAYPOINT (frame: MAV_FRAME of the upload; params as sent, kept for the download)."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0
    frame: int = 3  # MAV_FRAME_GLOBAL_RELATIVE_ALT
    param1: float = 0.0  # hold time, s (not used by a boat that does not stop)
    param2: float = 0.0  # acceptance radius, m
    param3: float = 0.0  # pass radius, m
    param4: float = math.nan  # yaw, deg
    autocontinue: int = 1


class Mission:
    def __init__(self, path: str | Path | None) -> None:
        self.path = Path(path) if path else None
        self.items: tuple[MissionItem, ...] = ()
        self.current = 0
        self.state = MissionState.NO_MISSION
        self.version = 0  # +1 on every change of the items (the leader restarts its flight)
        self.load_errors: list[str] = []
        if self.path is not None and self.path.exists():
            self._load()

    def _load(self) -> None:
        try:
            raw = json.loads(self.path.read_text())
            items = tuple(MissionItem(**{k: (math.nan if v is None else v) for k, v in d.items()}) for d in raw["items"])
        except (OSError, ValueError, TypeError, KeyError) as exc:
            self.load_errors.append(f"{self.path}: unreadable ({exc}); no mission")
            return
        self._set(items)

    def _set(self, items: tuple[MissionItem, ...]) -> None:
        self.items = items
        self.current = 1 if items else 0
        self.state = MissionState.NOT_STARTED if items else MissionState.NO_MISSION
        self.version += 1

    def replace(self, items: list[MissionItem]) -> None:
        """A completed upload: store it (atomically), then use it."""
        self._save(tuple(items))
        self._set(tuple(items))

    def clear(self) -> None:
        self.replace([])

    def set_current(self, seq: int) -> bool:
        if not 1 <= seq <= len(self.items):
            return False
        self.current = seq
        if self.state is MissionState.COMPLETE:
            self.state = MissionState.NOT_STARTED
        return True

    def _save(self, items: tuple[MissionItem, ...]) -> None:
        if self.path is None:
            return
        doc = {"items": [{k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                          for k, v in asdict(i).items()} for i in items]}
        write_text_atomic(self.path, json.dumps(doc, indent=1) + "\n")


def arrival_times_s(points: list[tuple[float, float]], speed_ms: float, turn_radius_m: float) -> list[float]:
    """Path time at which a paths.Waypoints(points, speed, radius) path passes points[1:]."""
    heading = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(points, points[1:])]
    t, out = 0.0, []
    for i in range(len(heading)):
        a, b = points[i], points[i + 1]
        leg = math.hypot(b[0] - a[0], b[1] - a[1])
        cut_in = 0.0 if i == 0 else turn_radius_m * math.tan(abs(wrap_pi(heading[i] - heading[i - 1])) / 2)
        last = i == len(heading) - 1
        cut_out = 0.0 if last else turn_radius_m * math.tan(abs(wrap_pi(heading[i + 1] - heading[i])) / 2)
        t += max(leg - cut_in - cut_out, 0.0) / speed_ms
        if last:
            out.append(t)
        else:
            arc_s = abs(wrap_pi(heading[i + 1] - heading[i])) * turn_radius_m / speed_ms
            out.append(t + arc_s / 2)  # the middle of the turn at points[i + 1]
            t += arc_s
    return out
