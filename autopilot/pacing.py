"""What starts each tick of the autopilot loop: the wall clock (real time) or the plant's state
messages (lockstep). Both hand the loop a ``Tick``; the loop body does not know which paced it.

- ``RealtimePacer``: absolute deadlines t0 + k T of ``FixedRateLoop`` (loop.py) on
  time.monotonic(); the rate is in sim time, so with a sped-up SITL plant (time_scale) the
  wall-clock rate is rate_hz x time_scale.
- ``LockstepPacer``: one tick per new own-state message (its plant tick and sim stamp are the
  tick and the deadline); while none comes for 0.2 s, ``on_idle`` runs (the vehicle keeps
  sending heartbeats). Which leader messages a tick uses is settled by leader_input.py.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Callable

from autopilot.loop import FixedRateLoop
from autopilot.own_state import OwnStateInput

IDLE_WAIT_S = 0.2


@dataclass(frozen=True, slots=True)
class Tick:
    index: int  # deadline index k (real time) or the plant tick of the own state (lockstep)
    deadline_ns: int  # clock deadline (real time) or the own state's sim stamp (lockstep)
    lateness_ns: int  # start - deadline (0 in lockstep)


STOP_POLL_S = 0.1  # a stop is seen within this (or one period, if shorter) of being asked


class RealtimePacer:
    """Sleeps with ``time.sleep`` (clock_nanosleep), not ``Event.wait``: a wake-up from an Event's
    timed lock costs twice the CPU here (measured on the 2-core VM: 100-110 against 50-60 us of
    thread CPU per 20 ms wait), paid at every tick of every vessel. A stop is seen at the next
    deadline, or within STOP_POLL_S at low rates."""

    def __init__(self, rate_hz: float, time_scale: float, stop: threading.Event) -> None:
        self._stop = stop
        self.timer = FixedRateLoop(rate_hz * time_scale, time.monotonic, self._sleep)

    def _sleep(self, dt_s: float) -> None:
        while dt_s > 0.0 and not self._stop.is_set():
            step = min(dt_s, STOP_POLL_S)
            time.sleep(step)
            dt_s -= step

    @property
    def overruns(self) -> int:
        return self.timer.overruns

    def next_tick(self) -> Tick | None:
        tt = self.timer.wait_next()
        if self._stop.is_set():
            return None
        return Tick(tt.tick, int(tt.deadline_s * 1e9), int(tt.lateness_s * 1e9))


class LockstepPacer:
    overruns = 0  # the plant waits for us: no deadline to miss

    def __init__(self, own: OwnStateInput, on_idle: Callable[[], None]) -> None:
        self._own = own
        self._on_idle = on_idle
        self._last_tick = -1

    def next_tick(self) -> Tick | None:
        if not self._own.event.wait(IDLE_WAIT_S):
            self._on_idle()
            return None
        self._own.event.clear()
        own, _ = self._own.latest()
        if own is None or own.tick == self._last_tick:
            return None
        self._last_tick = own.tick
        return Tick(own.tick, own.stamp_ns, 0)
