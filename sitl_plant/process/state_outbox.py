"""The states of a real-time state tick, put in the time the plant's ticks leave free.

A zenoh put costs 5-6 us of CPU and, in a burst, 18 us of wall time on average (p90 49 us: the
session's own threads share the cores), so 1 001 vessels' states put at once took 18 ms, and the
state tick (with their 4.7 ms fill) ran 28 ms against a 10 ms physics period. Every state tick
then overran and moved the plant's time origin (no catch-up burst: DESIGN.md "Timing model"):
0.77-0.88 x real time with 1 000 hulls (tests/benchmarks/run.py --only sea).

Now the state tick serializes its states and puts them for at most STATE_PUT_BUDGET of the
physics period; what is left goes out in the gaps before the next deadlines (``put_until``, from
the pacer), in vessel order. A small fleet's states all go out in the state tick as before; a
large one's reach their subscribers up to a few physics periods after their stamp (the stamp is
their sim time: an autopilot's state age counts it). States still waiting at the next state tick
(a plant with no gaps left: behind real time) are put then, before the new ones, and counted
(``late``): every state goes out, in order, none starves. Lockstep puts them all at once
(``put_until(inf)``): its wait needs every state out.
"""

from __future__ import annotations

import logging
import time
from collections import deque

log = logging.getLogger("usv-plant")

# share of the physics period the state tick itself may spend putting states
STATE_PUT_BUDGET = 0.5
# a put is not started closer than this to the next deadline (a put's p99 wall time is ~0.1 ms)
PUT_GUARD_S = 2e-4


class StateOutbox:
    """``pubs``: vessel id -> its usv/<id>/state publisher; ``period_s``: the physics period in
    wall seconds (real time), or None to put every state at once (lockstep)."""

    def __init__(self, pubs: dict, period_s: float | None, clock=time.monotonic) -> None:
        self.pubs = pubs
        self.budget_s = float("inf") if period_s is None else STATE_PUT_BUDGET * period_s
        self._pending: deque[tuple[object, bytes]] = deque()
        self._clock = clock
        self.late = 0  # states still waiting when the next state tick came (put then)
        self.late_ticks = 0  # state ticks that found states still waiting

    def __len__(self) -> int:
        return len(self._pending)

    def replace(self, items: list[tuple[object, bytes]]) -> int:
        """The new state tick's (publisher, payload) pairs, after putting any older ones still
        waiting; returns how many those were."""
        late = len(self._pending)
        self.late += late
        self.late_ticks += late > 0
        self.put_until(float("inf"))
        self._pending.extend(items)
        return late

    def publish(self, states, tick_start_s: float) -> None:
        """A state tick's VesselStates: serialized now (the plant refills its messages), put for
        the budget from the tick's start (the clock's time), the rest by ``put_until`` before the
        next deadlines."""
        if self.replace([(self.pubs[m.vessel_id], m.SerializeToString()) for m in states]) and (
                self.late_ticks == 1 or self.late_ticks % 100 == 0):
            log.warning("states put a state period late: %d at %d state ticks so far (the physics ticks leave too "
                        "little time to publish them)", self.late, self.late_ticks)
        self.put_until(tick_start_s + self.budget_s)

    def put_until(self, end_s: float) -> None:
        """Put pending states, in order, while the clock is before ``end_s`` - PUT_GUARD_S."""
        pending, clock, last = self._pending, self._clock, end_s - PUT_GUARD_S
        while pending and clock() < last:
            pub, payload = pending.popleft()
            pub.put(payload)
