"""One thread serving several vessels' fixed-rate loops in deadline order (``--host-many``).

With one loop thread per hosted vessel, every vessel's deadline wakes its own thread, and the
threads then queue for the one GIL: a tick that is due waits for another vessel's tick to give
the GIL up (up to the 5 ms switch interval), and N threads started together share their
deadlines, so their ticks pile up on the same instant (measured: 10 vessels a process, p99
lateness 9.8-11.8 ms on 2 cores, README "Real-time scale"). Here one thread runs them all:

- each vessel keeps its own ``FixedRateLoop`` (loop.py): its own deadlines t0_i + k T_i, its own
  overrun count and its dropped deadlines, exactly as if it ran alone;
- the first deadlines are staggered over one period (t0_i = t0 + i T_i / N), so N ticks of
  about 0.2 ms share a 20 ms period without waiting for one another;
- the thread sleeps (``time.sleep``, in chunks of at most ``poll_s`` so a stop is seen) until the
  earliest deadline, runs that vessel's tick and moves on: no GIL hand-off between the loops, and
  their ticks run one after the other on the same core, with its caches warm;
- after every tick it sleeps 0: an injected sleep that reads the vessels' input while it waits
  (host_many.HostedInput) gets a turn even when the ticks are behind and leave no time to wait.

Pure scheduling: the clock, the sleep and the ticks are injected (tests drive them with a fake
clock). A tick's lateness is the time from its deadline to its start, as ``RealtimePacer``'s.
"""

from __future__ import annotations

import heapq
import time
from typing import Callable, Sequence

from autopilot.loop import FixedRateLoop
from autopilot.pacing import STOP_POLL_S, Tick


def serve(timers: Sequence[FixedRateLoop], ticks: Sequence[Callable[[Tick], None]], should_stop: Callable[[], bool],
          clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], object] = time.sleep,
          poll_s: float = STOP_POLL_S, before: Callable[[int], None] | None = None) -> None:
    """Run ``ticks[i]`` at the deadlines of ``timers[i]`` until ``should_stop()``; ``before(i)``
    (if given) runs before each of vessel i's ticks (the process names the thread for its log)."""
    n = len(timers)
    if n != len(ticks):
        raise ValueError(f"{n} timers for {len(ticks)} ticks")
    t0 = clock()
    for i, t in enumerate(timers):
        t.start(t0 + i * t.period_s / n)
    heap = [(t.next_deadline_s, i) for i, t in enumerate(timers)]
    heapq.heapify(heap)
    while heap and not should_stop():
        deadline, i = heap[0]
        now = clock()
        if deadline > now:
            sleep(min(deadline - now, poll_s))
            continue
        timing = timers[i].take_due(now)  # None: it overran past its next deadline, which was dropped
        if timing is not None:
            if before is not None:
                before(i)
            ticks[i](Tick(timing.tick, int(timing.deadline_s * 1e9), int(timing.lateness_s * 1e9)))
            sleep(0.0)  # a turn for a sleep that reads input (host_many.HostedInput) when the ticks leave no time
        heapq.heapreplace(heap, (timers[i].next_deadline_s, i))
