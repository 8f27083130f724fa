"""Several vessels' autopilots in one process: ``usv-autopilot --host-many A.toml B.toml ...``.

Each vessel is still its own vehicle: its own ``AutopilotProcess`` with its own MAVLink link
(sysid, ports, signing), zenoh session (a participant with its own liveliness token), MCAP file,
parameter file and fixed-rate deadlines (its own overrun count). What they share is the
interpreter: the imports (about 55 MB of a vessel's 72 MB RSS: numpy, pymavlink, zenoh) and,
since their ticks run the same code, the CPU caches (a tick paced alone costs 3-4 times the same
tick run hot here: tests/benchmarks/bench_loop_tick.py).

The loops: in real time one thread (``loop-<sysid>`` of the vessel whose tick it runs, for the
log; ``[loop] rt_priority`` applies to it) serves every vessel's deadlines in order, staggered
over the period (tick_scheduler.py), pulls each vessel's own states just before its tick
(zenoh_link.py ``pull_state``) and reads their UDP MAVLink endpoints while it waits
(``HostedInput``). With a loop thread, a zenoh callback and UDP readers per vessel, the leader's
10 Hz streams and the plant's 50 Hz states woke ten threads at once, which queued for the GIL
ahead of the loops (py-spy --gil: readers 35 % of the GIL's time, callbacks 18 %, loops 45 %).
``--host-loop threads`` keeps that way (measured against it: tests/benchmarks/run.py --only
scale20). Lockstep vessels always have a loop thread each: each waits for its own plant states.
TCP endpoints keep their reader threads (one ground station at a time, rarely busy).

Why: on 2 cores 50 vessels one process each need 4 GB and more CPU than there is
(tests/benchmarks/run.py --only scale20,scale50: README "Real-time scale"); hosted 25 to a
process they take 15 MB each. For SITL swarms only: on a boat one vessel, one process.
With more vessels than the cores can tick (50 here), a loop thread at SCHED_RR that is always
behind never sleeps, and zenoh's normal-priority threads then deliver the states seconds late:
use ``rt_priority`` only where there is CPU to spare.

Fails together: a bad file is exit 2 naming it (nothing started); a vessel that cannot start
stops the ones already built (exit 1); a loop that ends without a stop being asked stops the
others (exit 1). SIGINT/SIGTERM stop every loop; every vessel then closes its MCAP and links.
"""

from __future__ import annotations

import logging
import select
import signal
import sys
import threading
import time
from collections import Counter
from typing import Callable

from autopilot.config import AutopilotConfig
from autopilot.rt_sched import raise_loop_priority
from autopilot.tick_scheduler import serve

log = logging.getLogger("usv-autopilot")
JOIN_POLL_S = 0.2  # how often the main thread looks for a loop that ended


def check_unique(cfgs: list[AutopilotConfig]) -> list[str]:
    """Problems only a set of vessels can have: one sysid twice, one parameter file twice."""
    out, ids, files = [], {}, {}
    for c in cfgs:
        if c.sysid in ids:
            out.append(f"{c.source}: vehicle.sysid {c.sysid} is also {ids[c.sysid]}'s")
        if c.param_file is not None and c.param_file in files:
            out.append(f"{c.source}: paths.param_file {c.param_file} is also {files[c.param_file]}'s")
        ids.setdefault(c.sysid, c.source)
        if c.param_file is not None:
            files.setdefault(c.param_file, c.source)
    return out


DRAIN_COST_ALPHA = 0.05  # weight of the newest drain in the running mean of their cost
DRAIN_GUARD = 2.0  # a timed wait starts a drain when the time left is over this many times that mean


class HostedInput:
    """The hosted vessels' UDP MAVLink endpoints, read by the loop thread while it waits for the
    next deadline (instead of a reader thread per endpoint: ten vessels' readers woken at once by
    the leader's 10 Hz streams stalled the loop 5-15 ms every 100-120 ms).

    Ticks come first. ``wait`` returns by its timeout. A timed wait (a deadline ahead) reads an
    endpoint (one drain, at most DRAIN_FRAMES frames) only while the time left is over DRAIN_GUARD
    times the running mean of what a drain costs (0.15-0.16 ms median, p90 0.24 ms, measured with
    20 followers hosted 10 to a process): a drain started just before the deadline would make
    that tick late by the rest of the drain. ``wait(0)``, the scheduler's turn after every tick,
    reads one endpoint whatever the time, as before: ticks that leave no time to wait still let
    input in, one endpoint a tick (25 vessels' 10 Hz leader streams are 250 drains a second; their
    ticks give 1 250 such turns). Deferring these too, with a 5 ms bound on how long input could
    wait, left 50 followers hosted 25 to a process with 30 of 50 converged and 273 overruns (one
    run, 2026-12-18): the bound let one drain in per 5 ms, under the 250 a second needed. The last
    part of a millisecond is slept, not polled (poll's timeout is in whole milliseconds)."""

    def __init__(self, links, clock: Callable[[], float] = time.monotonic) -> None:
        self.clock = clock
        self.ends = {fd: (link, conn) for link in links for fd, conn in link.udp_fds().items()}
        self._poll = select.poll()
        for fd in self.ends:
            self._poll.register(fd, select.POLLIN)
        self._turn = 0  # which endpoint is read first: rotates, so a flooded one cannot starve the rest
        self.drain_cost_s = 0.0  # running mean of a drain's duration
        self.deferred = 0  # timed waits that left ready input for later (not enough time left)

    def wait(self, timeout_s: float) -> None:
        horizon = self.clock() + max(timeout_s, 0.0)
        ms = int(timeout_s * 1e3) if timeout_s > 0.0 else 0
        ready = [fd for fd, _ in self._poll.poll(ms)]
        if not ready:
            if ms == 0 and timeout_s > 0.0:
                time.sleep(timeout_s)
            return
        self._turn = (self._turn + 1) % len(ready)
        for fd in ready[self._turn:] + ready[:self._turn]:
            now = self.clock()
            if timeout_s > 0.0 and horizon - now <= DRAIN_GUARD * self.drain_cost_s:
                self.deferred += 1
                time.sleep(max(horizon - now, 0.0))  # the input is ready, so poll would not wait
                return
            link, conn = self.ends[fd]
            link.drain(conn)
            done = self.clock()
            self.drain_cost_s += DRAIN_COST_ALPHA * ((done - now) - self.drain_cost_s)
            if done >= horizon:
                return


def serve_hosted(shared: list, asked: threading.Event) -> None:
    """The real-time vessels' ticks from the calling thread in deadline order (tick_scheduler.py),
    each after its own states are pulled (zenoh_link.py ``pull_state``), their UDP MAVLink
    endpoints read between the ticks (HostedInput), until a stop is asked."""
    me = threading.current_thread()
    names = [f"loop-{p.cfg.sysid}" for p in shared]
    pulls = [p.zenoh.pull_state for p in shared]

    def before(i: int) -> None:
        me.name = names[i]  # the tick's log lines name its vessel, as with a thread each
        pulls[i]()  # its own states since its last tick, read here rather than by a zenoh thread

    for p in shared:
        p.start(udp_readers=False)
    inputs = HostedInput([p.link for p in shared])
    refused: Counter = Counter()
    raise_loop_priority(max(p.cfg.rt_priority for p in shared), refused)  # after every reader thread started
    for p in shared:
        p.counters.update(refused)
    serve([p.pacer.timer for p in shared], [p._tick for p in shared],
          asked.is_set, sleep=inputs.wait, before=before)  # a hosted vessel's stop is only ever asked


def _build(cfgs: list[AutopilotConfig], hosted: bool):
    """Every vessel's AutopilotProcess, or None (one line said why) with the ones built closed."""
    from autopilot.process import AutopilotProcess

    procs: list[AutopilotProcess] = []
    try:
        for cfg in cfgs:
            procs.append(AutopilotProcess(cfg, hosted=hosted))
    except OSError as exc:
        print(f"usv-autopilot: cannot start vessel {cfg.sysid} ({cfg.source}): {exc}", file=sys.stderr, flush=True)
        for p in procs:
            p.close()
        return None
    return procs


def run_many(cfgs: list[AutopilotConfig], loop_threads: bool = False) -> int:
    """Every vessel of ``cfgs`` in this process. The real-time ones' ticks run from one thread in
    deadline order (tick_scheduler.py), unless ``loop_threads`` (a loop thread each, as lockstep
    vessels always have: each waits for its own plant states)."""
    procs = _build(cfgs, hosted=not loop_threads)
    if procs is None:
        return 1
    asked = threading.Event()

    def on_signal(signum, frame):
        asked.set()
        for p in procs:
            p.request_stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    failed: list[int] = []

    def ended(sysids: list[int]) -> None:
        if not asked.is_set():  # ended by itself: the others stop too
            failed.extend(sysids)
            log.error("vessel %s: loop ended unasked; stopping the %d others", ",".join(map(str, sysids)),
                      len(procs) - len(sysids))
            on_signal(None, None)

    def guarded(body, vessels: list) -> Callable[[], None]:
        def go() -> None:
            try:
                body()
            finally:  # which vessel stopped (or all, if the loop itself failed)
                ended([p.cfg.sysid for p in vessels if p.stop.is_set()] or [p.cfg.sysid for p in vessels])
        return go

    shared = [] if loop_threads else [p for p in procs if not p.lockstep]
    threads = [threading.Thread(target=guarded(p.run, [p]), name=f"loop-{p.cfg.sysid}") for p in procs if p not in shared]
    if shared:
        threads.append(threading.Thread(target=guarded(lambda: serve_hosted(shared, asked), shared),
                                        name=f"loop-{shared[0].cfg.sysid}"))
    try:
        for t in threads:
            t.start()
        while any(t.is_alive() for t in threads):
            for t in threads:
                t.join(JOIN_POLL_S)
    finally:
        if not asked.is_set():
            on_signal(None, None)
        for t in threads:
            t.join()
        for p in procs:
            p.close()
    return 1 if failed else 0
