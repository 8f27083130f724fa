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

    def wait_next(self) -> TickTiming:
        """Sleep until the next deadline and return its timing.

        If the previous tick overran one or more deadlines, they are dropped (counted) and the
        loop resumes at the next deadline still in the future: deadlines never drift and
        never bunch up.
        """
        now = self._clock()
        if self._t0 is None:
            self._t0 = now
            self._next = 0
        k = self._next
        deadline = self._t0 + k * self.period_s
        skipped = 0
        if now > deadline + self.period_s:  # missed at least the deadline after k
            k_now = int(math.floor((now - self._t0) / self.period_s))
            skipped = k_now + 1 - k
            k = k_now + 1
            deadline = self._t0 + k * self.period_s
            self.overruns += 1
            self.skipped_total += skipped
        if deadline > now:
            self._sleep(deadline - now)
        start = self._clock()
        self._next = k + 1
        return TickTiming(k, deadline, start, skipped)
