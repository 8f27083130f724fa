"""Kinematic paths: exact states at time t (no integration error). Used by the plant's virtual
leaders and by the autopilot's leader role as the moving target it tracks.

Each path returns (x_m, y_m, psi_rad, u_ms, v_ms, r_rads) with v = 0: a kinematic vessel that
moves along its heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.geometry import wrap_pi


@dataclass(frozen=True)
class StraightLine:
    x0_m: float
    y0_m: float
    psi_rad: float
    speed_ms: float

    def state(self, t_s: float) -> tuple[float, float, float, float, float, float]:
        s = self.speed_ms * t_s
        return (self.x0_m + s * math.cos(self.psi_rad), self.y0_m + s * math.sin(self.psi_rad),
                wrap_pi(self.psi_rad), self.speed_ms, 0.0, 0.0)


@dataclass(frozen=True)
class Circle:
    """Constant-speed circle through (x0, y0) with initial heading psi0.

    ``turn`` = +1 turns to starboard (clockwise seen from above in NED, r > 0), -1 to port.
    Centre c = p0 + R (cos(psi0 + turn pi/2), sin(psi0 + turn pi/2)); p(t) = c - R (cos(psi + turn pi/2), ...).
    """

    x0_m: float
    y0_m: float
    psi0_rad: float
    speed_ms: float
    radius_m: float
    turn: int = 1

    def state(self, t_s: float) -> tuple[float, float, float, float, float, float]:
        r = self.turn * self.speed_ms / self.radius_m
        psi = self.psi0_rad + r * t_s
        a0 = self.psi0_rad + self.turn * math.pi / 2
        cx = self.x0_m + self.radius_m * math.cos(a0)
        cy = self.y0_m + self.radius_m * math.sin(a0)
        a = psi + self.turn * math.pi / 2
        return (cx - self.radius_m * math.cos(a), cy - self.radius_m * math.sin(a), wrap_pi(psi),
                self.speed_ms, 0.0, r)


@dataclass(frozen=True)
class Waypoints:
    """Straight legs between waypoints joined by constant-rate turns of ``turn_radius_m``.

    Built as a list of segments (line or arc), each exact; the path stops being extended after
    the last waypoint (it continues straight on the final leg).
    """

    points: tuple[tuple[float, float], ...]
    speed_ms: float
    turn_radius_m: float

    def __post_init__(self):
        if len(self.points) < 2:
            raise ValueError("waypoints: at least two points are needed")
        segs = []  # (t_start, kind, params)
        t = 0.0
        pts = [tuple(map(float, p)) for p in self.points]
        heading = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(pts, pts[1:])]
        start = pts[0]
        for i in range(len(heading)):
            a, b = pts[i], pts[i + 1]
            leg = math.hypot(b[0] - a[0], b[1] - a[1])
            cut_in = 0.0 if i == 0 else self._cut(heading[i - 1], heading[i])
            cut_out = 0.0 if i == len(heading) - 1 else self._cut(heading[i], heading[i + 1])
            length = leg - cut_in - cut_out
            if length < -1e-9:
                raise ValueError(f"waypoints: leg {i} too short for turn radius {self.turn_radius_m} m")
            segs.append((t, "line", (start, heading[i])))
            t += max(length, 0.0) / self.speed_ms
            start = (start[0] + length * math.cos(heading[i]), start[1] + length * math.sin(heading[i]))
            if i < len(heading) - 1:
                dpsi = wrap_pi(heading[i + 1] - heading[i])
                turn = 1 if dpsi >= 0 else -1
                segs.append((t, "arc", (start, heading[i], turn, dpsi)))
                arc = Circle(start[0], start[1], heading[i], self.speed_ms, self.turn_radius_m, turn)
                dt_arc = abs(dpsi) * self.turn_radius_m / self.speed_ms
                st = arc.state(dt_arc)
                t += dt_arc
                start = (st[0], st[1])
        object.__setattr__(self, "_segs", tuple(segs))

    def _cut(self, h0: float, h1: float) -> float:
        return self.turn_radius_m * math.tan(abs(wrap_pi(h1 - h0)) / 2)

    def state(self, t_s: float):
        seg = self._segs[0]
        for s in self._segs:
            if s[0] <= t_s:
                seg = s
        t0, kind, prm = seg
        tau = t_s - t0
        if kind == "line":
            (x0, y0), h = prm
            return StraightLine(x0, y0, h, self.speed_ms).state(tau)
        (x0, y0), h, turn, _ = prm
        return Circle(x0, y0, h, self.speed_ms, self.turn_radius_m, turn).state(tau)
