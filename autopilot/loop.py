"""Fixed-rate loop timing: absolute deadlines t0 + k T, overruns counted, no catch-up burst.

The clock and the sleep are injected (tests drive them; the process passes time.monotonic and an
interruptible wait). The autopilot's loop body does not know whether it is paced by this or, in
lockstep, by the plant's state messages: both hand it a ``TickTiming``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True, slots=True)
class TickTiming:
    tick: int  # index k of the deadline served
    deadline_s: float  # t0 + k T (clock time)
    start_s: float  # when the tick actually started
    skipped: int  # deadlines dropped before this one because the previous tick overran

    @property
    def lateness_s(self) -> float:
        return self.start_s - self.deadline_s


class FixedRateLoop:
    def __init__(self, rate_hz: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], object] = time.sleep) -> None:
        if not (math.isfinite(rate_hz) and rate_hz > 0):
            raise ValueError(f"rate_hz must be finite and > 0, got {rate_hz!r}")
        self.period_s = 1.0 / rate_hz
        self._clock = clock
        self._sleep = sleep
        self._t0: float | None = None
        self._next = 0
        self.overruns = 0  # ticks whose work ran past the next deadline
        self.skipped_total = 0
        self._pending_skip = 0  # dropped by take_due, reported with the next tick it serves

    def start(self, t0_s: float) -> None:
        """Set the first deadline (t0) instead of taking it at the first wait: a scheduler serving
        several loops staggers them (tick_scheduler.py)."""
        self._t0, self._next = t0_s, 0

    @property
    def next_deadline_s(self) -> float:
        """The deadline to serve next (after a start or the first wait)."""
        return self._t0 + self._next * self.period_s

    def _drop_missed(self, now: float) -> int:
        """If the previous tick overran one or more deadlines, drop them (counted) and move to
        the next deadline still in the future: deadlines never drift and never bunch up."""
        k = self._next
        if now <= self._t0 + (k + 1) * self.period_s:  # not past the deadline after k
            return 0
        k_now = int(math.floor((now - self._t0) / self.period_s))
        skipped = k_now + 1 - k
        self._next = k_now + 1
        self.overruns += 1
        self.skipped_total += skipped
        return skipped

    def wait_next(self) -> TickTiming:
        """Sleep until the next deadline and return its timing (missed deadlines dropped)."""
        now = self._clock()
        if self._t0 is None:
            self.start(now)
        skipped = self._drop_missed(now)
        deadline = self.next_deadline_s
        if deadline > now:
            self._sleep(deadline - now)
        start = self._clock()
        k = self._next
        self._next = k + 1
        return TickTiming(k, deadline, start, skipped)

    def take_due(self, now: float) -> TickTiming | None:
        """Without sleeping, for a scheduler serving several loops: the tick due at ``now`` (it
        starts now), or None if none is due yet (missed deadlines are dropped first, as in
        ``wait_next``; the count goes with the next tick served)."""
        self._pending_skip += self._drop_missed(now)
        deadline = self.next_deadline_s
        if deadline > now:
            return None
        k, skipped = self._next, self._pending_skip
        self._next, self._pending_skip = k + 1, 0
        return TickTiming(k, deadline, now, skipped)
