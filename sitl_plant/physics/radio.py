"""The leader's telemetry link as a follower receives it: ``LeaderLink``.

The leader sends at ``rate_hz`` (message n at n / rate_hz); each message is lost or delivered by a
two-state Gilbert–Elliott chain (good: delivered; bad: lost), with
    P(good -> bad) = p = loss / (burst_len (1 - loss)),   P(bad -> good) = 1 / burst_len,
so the stationary loss is ``loss`` and a burst lasts ``burst_len`` messages on average; a
delivered message arrives ``latency_s`` after it was sent. One seeded stream per follower, one
draw per message, so the simulator and the swarm's link proxy lose the same messages.
"""

from __future__ import annotations

import numpy as np

from sitl_plant.impairments import LeaderLinkImpairment


class GilbertElliott:
    def __init__(self, loss: float, burst_len: float, seed) -> None:
        self.p_gb = 0.0 if loss <= 0 else min(loss / (burst_len * (1.0 - loss)), 1.0)
        self.p_bg = 1.0 / burst_len
        self.bad = False
        self._rng = np.random.default_rng(seed)

    def lost(self) -> bool:
        """Advance one message; True if it is lost."""
        u = self._rng.random()
        self.bad = (u >= self.p_bg) if self.bad else (u < self.p_gb)
        return self.bad


class LeaderLink:
    """For one follower: which sent messages arrive, and when."""

    def __init__(self, cfg: LeaderLinkImpairment, follower_index: int) -> None:
        self.cfg = cfg
        self.period_s = 1.0 / cfg.rate_hz
        self.chain = GilbertElliott(cfg.loss, cfg.burst_len, [cfg.seed, follower_index])
        self.sent = 0
        self.lost = 0

    def send(self) -> float | None:
        """The next message is sent; its delay (s) if delivered, None if lost."""
        self.sent += 1
        if self.chain.lost():
            self.lost += 1
            return None
        return self.cfg.latency_s
