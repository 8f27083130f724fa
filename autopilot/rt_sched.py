"""Real-time scheduling of the loop thread: ``[loop] rt_priority`` (0 = off, 1..99).

On a computer shared with other work (a boat's companion computer running cameras and logging,
or a SITL box running ten vessels and a flood of hostile traffic), a loop woken at its deadline
waits behind whatever else is runnable: with normal (CFS) scheduling its lateness grows with the
box's load, not with its own work. ArduPilot on Linux runs its main loop SCHED_FIFO for this
reason. Here the loop thread alone asks SCHED_RR at ``rt_priority``: the MAVLink reader threads,
the recorder's sync thread and zenoh's threads stay at normal priority, so a flood on a
MAVLink port or a slow disk cannot take the core from the loop, and the loop (which sleeps to
its next deadline every tick) cannot starve them. Call it from the loop thread after the other
threads are started (a thread inherits its creator's policy).

Measured with tests/benchmarks/bench_flood.py (10 followers on 2 cores, 5 000 hostile frames/s
per vessel): loop lateness p99 6-10 ms at normal priority, under 2 ms with the loop at SCHED_RR.

Asking needs CAP_SYS_NICE or an RLIMIT_RTPRIO of at least the priority (systemd:
``LimitRTPRIO=``, deploy/onboard/). Refused, the loop runs at normal priority: one warning,
and the refusal is counted (``rt_priority_refused``), never fatal.
"""

from __future__ import annotations

import gc
import logging
import os
from collections import Counter

log = logging.getLogger("usv-autopilot")


def raise_loop_priority(priority: int, counters: Counter) -> bool:
    """SCHED_RR at ``priority`` for the calling thread; True if granted (or nothing asked)."""
    if priority <= 0:
        return True
    try:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(priority))  # 0: this thread (Linux)
    except (OSError, AttributeError) as exc:  # EPERM without the capability; no sched_* off Linux
        counters["rt_priority_refused"] += 1
        log.warning("loop.rt_priority %d refused (%s): the loop runs at normal priority "
                    "(grant CAP_SYS_NICE or LimitRTPRIO=%d)", priority, getattr(exc, "strerror", None) or exc,
                    priority)
        return False
    log.info("loop thread at SCHED_RR priority %d", priority)
    return True


_collected = False  # the process's start-up garbage was collected (settle_heap)


def settle_heap() -> None:
    """Before the first tick: collect the start-up garbage once, then freeze every object built
    so far (imports, dialects, each vessel's links, stores and recorders) out of the cyclic
    collector's reach (``gc.freeze``). The collector still runs, but a full collection then
    walks only what the loop made since, not the whole heap: measured in a ``--host-many 25``
    process, a full collection took 26-31 ms, which stopped every hosted loop for longer than a
    period (the only overruns of a 60 s, 50-follower run, ``tests/benchmarks/run.py --only
    scale50``); the plant's took 10-15 ms. Later calls (the next hosted vessel) only freeze."""
    global _collected
    if not _collected:
        gc.collect()
        _collected = True
    gc.freeze()
