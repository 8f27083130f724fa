"""The loop thread's real-time scheduling (autopilot/rt_sched.py) and the real-time pacer's sleep.

A real usv-autopilot with ``[loop] rt_priority``: where this machine lets a process ask for
SCHED_RR, exactly its loop thread runs SCHED_RR at that priority and every other thread (MAVLink
readers, the recorder's sync thread, zenoh's) stays at normal priority; where it does not, the
process says so once and flies on at normal priority.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from collections import Counter

import pytest

from conftest import cli
from plantproc import free_port, stop
from swarmproc import start_autopilot, write_vessel_config

from autopilot import rt_sched
from autopilot.pacing import STOP_POLL_S, RealtimePacer

PRIORITY = 7


def _may_ask_rr() -> bool:
    """Whether a process here may take SCHED_RR (asked in a child, so this one stays as it is)."""
    code = f"import os; os.sched_setscheduler(0, os.SCHED_RR, os.sched_param({PRIORITY}))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


def _config(tmp_path, rt_priority):
    cfg = write_vessel_config(tmp_path / "v2.toml", 2, "follower",
                              [f"udpout:127.0.0.1:{free_port()}", f"udpin:127.0.0.1:{free_port()}"], free_port(),
                              "realtime", tmp_path, {})
    cfg.write_text(cfg.read_text().replace('pacing = "realtime"', f'pacing = "realtime"\nrt_priority = {rt_priority}'))
    return cfg


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SCHED_RR per thread is Linux's")
def test_only_the_loop_thread_runs_real_time(tmp_path):
    p = start_autopilot(_config(tmp_path, PRIORITY))
    try:
        time.sleep(0.5)
        tids = [int(t) for t in os.listdir(f"/proc/{p.pid}/task")]
        policies = {t: (os.sched_getscheduler(t), os.sched_getparam(t).sched_priority) for t in tids}
    finally:
        _, err = stop(p)
    assert len(tids) >= 4, "readers, sync and zenoh threads are running beside the loop"
    if _may_ask_rr():
        assert policies[p.pid] == (os.SCHED_RR, PRIORITY), "the loop (main) thread asked SCHED_RR"
        others = {t: v for t, v in policies.items() if t != p.pid}
        assert all(v == (os.SCHED_OTHER, 0) for v in others.values()), f"only the loop thread: {others}"
        assert "refused" not in err
    else:
        assert all(v == (os.SCHED_OTHER, 0) for v in policies.values())
        assert f"loop.rt_priority {PRIORITY} refused" in err, err[-2000:]


def test_no_priority_asked_leaves_every_thread_normal(tmp_path):
    p = start_autopilot(_config(tmp_path, 0))
    try:
        time.sleep(0.3)
        pol = {int(t): os.sched_getscheduler(int(t)) for t in os.listdir(f"/proc/{p.pid}/task")}
    finally:
        stop(p)
    assert set(pol.values()) == {os.SCHED_OTHER}


def test_a_refusal_is_counted_and_not_fatal(monkeypatch):
    def refuse(*_):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    counters: Counter = Counter()
    assert rt_sched.raise_loop_priority(5, counters) is False
    assert counters["rt_priority_refused"] == 1
    assert rt_sched.raise_loop_priority(0, counters) is True  # nothing asked, nothing refused
    assert counters["rt_priority_refused"] == 1


@pytest.mark.parametrize("value, message", [("100", "loop.rt_priority: 100 outside [0, 99]"),
                                            ("-1", "loop.rt_priority: -1 outside [0, 99]"),
                                            ('"high"', "loop.rt_priority: expected int, got 'high'")])
def test_a_bad_priority_is_one_line_and_exit_2(tmp_path, value, message):
    cfg = _config(tmp_path, value)
    r = subprocess.run([cli("usv-autopilot"), "--config", str(cfg), "--check-config"], capture_output=True, text=True)
    assert r.returncode == 2
    assert message in r.stderr, r.stderr


def test_the_realtime_pacer_sees_a_stop_within_its_poll_at_a_low_rate():
    stop_ev = threading.Event()
    pacer = RealtimePacer(1.0, 1.0, stop_ev)  # 1 Hz: a 1 s sleep between ticks
    assert pacer.next_tick() is not None  # tick 0 at once
    threading.Timer(0.2, stop_ev.set).start()
    t0 = time.monotonic()
    assert pacer.next_tick() is None, "stopped, not a tick"
    assert time.monotonic() - t0 < 0.2 + STOP_POLL_S + 0.1, "a stop ends the sleep within STOP_POLL_S"


def test_the_realtime_pacer_keeps_its_deadlines():
    pacer = RealtimePacer(50.0, 1.0, threading.Event())
    ticks = [pacer.next_tick() for _ in range(26)]
    assert [t.index for t in ticks] == list(range(26)), "no deadline skipped on an idle loop"
    span_s = (ticks[-1].deadline_ns - ticks[0].deadline_ns) * 1e-9
    assert span_s == pytest.approx(0.5, abs=1e-9), "absolute deadlines t0 + k T"
    assert all(t.lateness_ns >= 0 for t in ticks), "never woken before the deadline"


def test_settle_heap_collects_once_and_freezes_what_was_built():
    """In a child interpreter (a frozen heap is the process's for good): objects built before
    settle_heap are out of the cyclic collector's generations (a full collection in the loop no
    longer walks them), objects made later are in them, and only the first call collects."""
    code = """
import gc
from autopilot import rt_sched
calls = []
real = gc.collect
gc.collect = lambda *a: calls.append(a) or real(*a)
built = [[i] for i in range(1000)]
rt_sched.settle_heap()
later = [[i] for i in range(10)]
rt_sched.settle_heap()
newest = [[0]]
tracked = {id(o) for o in gc.get_objects()}
print(len(calls), gc.get_freeze_count() > 1000, id(built) in tracked, id(later) in tracked, id(newest) in tracked)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["1", "True", "False", "False", "True"]
