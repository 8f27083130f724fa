"""Virtual-leader paths (the implementation lives in autopilot.paths: the onboard leader role
flies the same paths)."""

from autopilot.paths import Circle, StraightLine, Waypoints

__all__ = ["Circle", "StraightLine", "Waypoints"]
