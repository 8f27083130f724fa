"""Several vessels' autopilots in one process: ``usv-autopilot --host-many A.toml B.toml ...``.

Each vessel is still its own vehicle: its own ``AutopilotProcess`` with its own MAVLink link
(sysid, ports, signing), zenoh session (a participant with its own liveliness token), MCAP file,
parameter file, pacer and loop thread (``loop-<sysid>``; ``[loop] rt_priority`` applies to it).
What they share is the interpreter: the imports (about 55 MB of a vessel's 72 MB RSS: numpy,
pymavlink, zenoh) and, since their ticks run the same code, the CPU caches (a tick paced alone
costs 3-4 times the same tick run hot here: tests/benchmarks/bench_loop_tick.py). The GIL
serializes their ticks; each loop keeps its own absolute deadlines.

Why: on 2 cores 50 vessels one process each need 4 GB and more CPU than there is
(tests/benchmarks/run.py --only scale20,scale50: README "Real-time scale"); hosted 25 to a
process they take 15 MB each, though their loop threads then queue for one GIL. For SITL swarms
only: on a boat one vessel, one process.

Fails together: a bad file is exit 2 naming it (nothing started); a vessel that cannot start
stops the ones already built (exit 1); a loop that ends without a stop being asked stops the
others (exit 1). SIGINT/SIGTERM stop every loop; every vessel then closes its MCAP and links.
"""

from __future__ import annotations

import logging
import signal
import sys
import threading

from autopilot.config import AutopilotConfig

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


def run_many(cfgs: list[AutopilotConfig]) -> int:
    from autopilot.process import AutopilotProcess

    procs: list[AutopilotProcess] = []
    try:
        for cfg in cfgs:
            procs.append(AutopilotProcess(cfg))
    except OSError as exc:
        print(f"usv-autopilot: cannot start vessel {cfg.sysid} ({cfg.source}): {exc}", file=sys.stderr, flush=True)
        for p in procs:
            p.close()
        return 1
    asked = threading.Event()

    def on_signal(signum, frame):
        asked.set()
        for p in procs:
            p.request_stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    failed: list[int] = []

    def loop(p) -> None:
        try:
            p.run()
        finally:
            if not asked.is_set():  # ended by itself: the others stop too
                failed.append(p.cfg.sysid)
                log.error("vessel %d: loop ended unasked; stopping the %d others", p.cfg.sysid, len(procs) - 1)
                on_signal(None, None)

    threads = [threading.Thread(target=loop, args=(p,), name=f"loop-{p.cfg.sysid}") for p in procs]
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
