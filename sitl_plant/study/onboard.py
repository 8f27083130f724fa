"""What the follower's autopilot sees of its leader, modelled in the simulator: ``LeaderFeed``.

With ``[impairments.leader_link]`` disabled the controller gets the leader's true state at every
tick (the paper's assumption). Enabled, each follower gets what the autopilot would: the leader
sends GLOBAL_POSITION_INT (+ ATTITUDE yawspeed) at ``rate_hz``, quantised as MAVLink carries it
(1e-7 deg, cm/s, cdeg); ``radio.LeaderLink`` drops messages in bursts and delays the rest by
``latency_s``; the autopilot's own ``LeaderTracker`` (same class, fed as
``autopilot.leader_input`` feeds it in real time: a fix taken as LEAD_LATENCY_S older than its
arrival, extrapolated at most LEAD_EXTRAP_S) turns the arrivals into an estimate at the tick.
The simulator has no failsafe: between fixes the estimate stays extrapolated instead of
switching to HOLD after FS_LEAD_TMO_S.
"""

from __future__ import annotations

import heapq
import math

from autopilot.control import VesselState
from autopilot.geodesy import GeoOrigin
from autopilot.leader_tracker import LeaderTracker

from sitl_plant.impairments import LeaderLinkImpairment
from sitl_plant.physics.radio import LeaderLink

class LeaderFeed:
    def __init__(self, cfg: LeaderLinkImpairment, follower_index: int, origin: GeoOrigin, leader_path,
                 extrapolation_s: float, latency_s: float) -> None:
        """extrapolation_s, latency_s: the autopilot's LEAD_EXTRAP_S and LEAD_LATENCY_S."""
        self.cfg = cfg
        self.link = LeaderLink(cfg, follower_index) if cfg.enabled else None
        self.origin = origin
        self.path = leader_path
        self.latency_s = latency_s
        self.tracker = LeaderTracker(origin, timeout_s=math.inf, max_extrapolation_s=extrapolation_s)
        self._next_send = 0
        self._in_flight: list[tuple[float, int, tuple]] = []  # (arrival time, n, message fields)
        self.delivered = 0

    def leader_at(self, t_s: float, truth: VesselState) -> VesselState | None:
        """The leader as the controller sees it at t_s (None before the first fix arrives)."""
        if self.link is None:
            return truth
        period = self.link.period_s
        while self._next_send * period <= t_s + 1e-9:
            t_sent = self._next_send * period
            delay = self.link.send()
            if delay is not None:
                heapq.heappush(self._in_flight, (t_sent + delay, self._next_send, self._fields(t_sent)))
            self._next_send += 1
        while self._in_flight and self._in_flight[0][0] <= t_s + 1e-9:
            t_rx, _, (lat, lon, vx, vy, hdg, r) = heapq.heappop(self._in_flight)
            t_fix = t_rx - self.latency_s  # as autopilot/leader_input.py in real time
            self.tracker.on_global_position_int(t_fix, lat, lon, vx, vy, hdg)
            self.tracker.on_attitude(t_fix, r)
            self.delivered += 1
        return self.tracker.estimate(t_s)

    def _fields(self, t_s: float) -> tuple:
        """GLOBAL_POSITION_INT and ATTITUDE fields of the leader at t_s, as telemetry_encode sends them."""
        x, y, psi, u, v, r = self.path.state(t_s)
        lat, lon = self.origin.to_geodetic(x, y)
        c, s = math.cos(psi), math.sin(psi)
        vn, ve = u * c - v * s, u * s + v * c
        hdg = int(round(math.degrees(psi) % 360.0 * 100)) % 36000
        return (int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(vn * 100)), int(round(ve * 100)), hdg, float(r))
