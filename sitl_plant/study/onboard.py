"""What the follower's autopilot sees of its leader, modelled in the simulator: ``LeaderFeed``.

With ``[impairments.leader_link]`` disabled the controller gets the leader's true state at every
tick (the paper's assumption). Enabled, each follower gets what the autopilot would: the leader
sends GLOBAL_POSITION_INT (+ ATTITUDE yawspeed) at ``rate_hz``, quantised as MAVLink carries it
(1e-7 deg, cm/s, cdeg); ``radio.LeaderLink`` drops messages in bursts and delays the rest by
``latency_s``; the autopilot's own ``LeaderTracker`` (same class, fed as
``autopilot.leader_input`` feeds it in real time: a fix taken as LEAD_LATENCY_S older than its
arrival, extrapolated LEAD_EXTRAP_S and faded by LEAD_FADE_S beyond) turns the arrivals into an
estimate at the tick.
The simulator has no failsafe: between fixes the estimate stays extrapolated instead of
switching to HOLD after FS_LEAD_TMO_S.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from autopilot.control import VesselState
from autopilot.control.batch_math import wrap_pi as wrap_pi_array
from autopilot.geodesy import GeoOrigin
from autopilot.leader_tracker import LeaderTracker, faded

from sitl_plant.impairments import LeaderLinkImpairment
from sitl_plant.physics.radio import LeaderLink

class LeaderFeed:
    def __init__(self, cfg: LeaderLinkImpairment, follower_index: int, origin: GeoOrigin, leader_path,
                 extrapolation_s: float, latency_s: float, fade_s: float = math.inf) -> None:
        """extrapolation_s, latency_s, fade_s: the autopilot's LEAD_EXTRAP_S, LEAD_LATENCY_S, LEAD_FADE_S."""
        self.cfg = cfg
        self.link = LeaderLink(cfg, follower_index) if cfg.enabled else None
        self.origin = origin
        self.path = leader_path
        self.latency_s = latency_s
        self.tracker = LeaderTracker(origin, timeout_s=math.inf, max_extrapolation_s=extrapolation_s, fade_s=fade_s)
        self._next_send = 0
        self._in_flight: list[tuple[float, int, tuple]] = []  # (arrival time, n, message fields)
        self.delivered = 0

    def leader_at(self, t_s: float, truth: VesselState) -> VesselState | None:
        """The leader as the controller sees it at t_s (None before the first fix arrives)."""
        if self.link is None:
            return truth
        self.deliver(t_s)
        return self.tracker.estimate(t_s)

    def next_event_s(self) -> float:
        """When deliver() next has something to do: the next send or the next arrival."""
        nxt = self._next_send * self.link.period_s
        return min(nxt, self._in_flight[0][0]) if self._in_flight else nxt

    def deliver(self, t_s: float) -> None:
        """Send what the leader sends up to t_s, feed the tracker what has arrived by t_s."""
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

    def _fields(self, t_s: float) -> tuple:
        """GLOBAL_POSITION_INT and ATTITUDE fields of the leader at t_s, as telemetry_encode sends them."""
        x, y, psi, u, v, r = self.path.state(t_s)
        lat, lon = self.origin.to_geodetic(x, y)
        c, s = math.cos(psi), math.sin(psi)
        vn, ve = u * c - v * s, u * s + v * c
        hdg = int(round(math.degrees(psi) % 360.0 * 100)) % 36000
        return (int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(vn * 100)), int(round(ve * 100)), hdg, float(r))


class BatchLeaderFeeds:
    """LeaderFeed for L lanes (the batch engine): each lane keeps its own LeaderFeed and
    LeaderTracker, fed scalar on the ticks a message is sent or arrives (a few in ten at 50 Hz);
    the estimate at every tick is LeaderTracker.estimate over arrays (its _extrapolate term by
    term: the same bits). The tracker here has no gate and timeout_s = inf, as LeaderFeed builds it."""

    def __init__(self, feeds: list[LeaderFeed]) -> None:
        self.feeds = feeds
        n = len(feeds)
        self.has_fix = np.zeros(n, dtype=bool)
        self.fix = np.zeros((6, n))  # rx_time_s, x, y, psi, u, v of each lane's last fix
        self.yaw = np.array([[-np.inf] * n, [0.0] * n, [0.0] * n])  # ATTITUDE rx time, yawspeed; r_est
        self.horizon_s = np.array([f.tracker.max_extrapolation_s for f in feeds])
        self.fade_s = [f.tracker.fade_s for f in feeds]
        self.att_timeout_s = np.array([f.tracker.attitude_timeout_s for f in feeds])
        self._next_s = -math.inf
        sent: dict[float, tuple] = {}  # every lane's leader sends the same message at the same time
        first = feeds[0]._fields

        def fields(t_s: float) -> tuple:
            if t_s not in sent:
                sent[t_s] = first(t_s)
            return sent[t_s]

        for f in feeds:
            f._fields = fields

    def leader_at(self, t_s: float, truth: tuple) -> tuple[tuple, np.ndarray]:
        """(x, y, psi, u, v, r) arrays of each lane's estimate at t_s (the truth where a lane has
        no fix yet), and the lanes that have one."""
        if self._next_s <= t_s + 1e-9:
            self._deliver(t_s)
        return self._estimate(t_s, truth), self.has_fix

    def _deliver(self, t_s: float) -> None:
        nxt = math.inf
        for j, f in enumerate(self.feeds):
            if f.next_event_s() <= t_s + 1e-9:
                f.deliver(t_s)
                tr = f.tracker
                if tr.fix is not None:
                    fx = tr.fix
                    self.has_fix[j] = True
                    self.fix[:, j] = (fx.rx_time_s, fx.x_m, fx.y_m, fx.psi_rad, fx.u_ms, fx.v_ms)
                    self.yaw[:, j] = (*(tr._yawspeed or (-math.inf, 0.0)), tr._r_est)
            nxt = min(nxt, f.next_event_s())
        self._next_s = nxt

    def _estimate(self, now_s: float, truth: tuple) -> tuple:
        """LeaderTracker.estimate -> yaw_rate, _extrapolate, per lane."""
        rx, fx, fy, fpsi, u, v = self.fix
        r = np.where(now_s - self.yaw[0] <= self.att_timeout_s, self.yaw[1], self.yaw[2])
        d = now_s - rx
        d = np.where(0.0 > d, 0.0, d)  # max(now - rx, 0.0)
        dt = np.where(self.horizon_s < d, self.horizon_s, d)  # min(., horizon)
        scale = None
        past = np.nonzero(self.has_fix & (now_s - rx > self.horizon_s))[0]
        if len(past):  # a few lanes in a loss burst: LeaderTracker.faded per lane (math.exp's bits)
            scale = np.ones_like(dt)
            for j in past:
                dt[j], scale[j] = faded(now_s - rx[j], self.horizon_s[j], self.fade_s[j])
        dpsi = r * dt
        with np.errstate(divide="ignore", invalid="ignore"):
            sa, ca = np.sin(dpsi), np.cos(dpsi)
            small = np.abs(dpsi) < 1e-9
            bx = np.where(small, u * dt, (u * sa - v * (1.0 - ca)) / r)
            by = np.where(small, v * dt, (u * (1.0 - ca) + v * sa) / r)
        c, s = np.cos(fpsi), np.sin(fpsi)
        if scale is not None:
            u, v, r = u * scale, v * scale, r * scale  # the faded motion (1.0 elsewhere: same bits)
        est = (fx + c * bx - s * by, fy + s * bx + c * by, wrap_pi_array(fpsi + dpsi), u, v, r)
        return tuple(np.where(self.has_fix, e, t) for e, t in zip(est, truth))
