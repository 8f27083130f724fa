"""One thread serving several vessels' fixed-rate loops (autopilot/tick_scheduler.py).

The reference is FixedRateLoop.wait_next: a vessel served by the scheduler must see exactly the
deadlines, overruns and dropped deadlines it would see running alone with the same work.
"""

from __future__ import annotations

import pytest

from autopilot.loop import FixedRateLoop
from autopilot.tick_scheduler import serve
from test_autopilot_pieces import FakeClock  # t = 100 s, sleep advances it


def _run(n, rate_hz, work_s, ticks_each, clock=None):
    """Serve n vessels; work_s(i, k) is the work of vessel i's k-th tick. Returns the timers and
    per vessel the list of (tick index, deadline, start, lateness)."""
    c = clock or FakeClock()
    timers = [FixedRateLoop(rate_hz, c, c.sleep) for _ in range(n)]
    seen = [[] for _ in range(n)]

    def make(i):
        def tick(t):
            seen[i].append((t.index, t.deadline_ns * 1e-9, c.t, t.lateness_ns * 1e-9))
            c.t += work_s(i, len(seen[i]) - 1)
        return tick

    serve(timers, [make(i) for i in range(n)], lambda: min(len(s) for s in seen) >= ticks_each, clock=c,
          sleep=c.sleep)
    return timers, seen, c


def test_staggered_deadlines_each_vessel_on_time_when_the_work_fits():
    n, T = 4, 0.02
    timers, seen, _ = _run(n, 50.0, lambda i, k: 0.0002, 200)  # 4 x 0.2 ms in a 20 ms period
    t0 = seen[0][0][1]
    for i in range(n):
        for idx, deadline, start, lateness in seen[i][:200]:
            assert deadline == pytest.approx(t0 + i * T / n + idx * T, abs=1e-9), "absolute, staggered by T/n"
            assert lateness == pytest.approx(0.0, abs=1e-9) and start == pytest.approx(deadline, abs=1e-9)
        assert [s[0] for s in seen[i][:200]] == list(range(200)), "no deadline dropped"
        assert timers[i].overruns == 0


def test_ticks_run_in_deadline_order():
    n = 3
    order = []
    c = FakeClock()
    timers = [FixedRateLoop(50.0, c, c.sleep), FixedRateLoop(20.0, c, c.sleep), FixedRateLoop(50.0, c, c.sleep)]

    def make(i):
        def tick(t):
            order.append((t.deadline_ns, i))
            c.t += 0.001
        return tick

    serve(timers, [make(i) for i in range(n)], lambda: len(order) >= 300, clock=c, sleep=c.sleep)
    assert [d for d, _ in order] == sorted(d for d, _ in order), "earliest deadline first"
    counts = [sum(1 for _, i in order if i == j) for j in range(n)]
    assert counts[0] == pytest.approx(2.5 * counts[1], abs=3) and abs(counts[0] - counts[2]) <= 1, counts


def test_a_long_tick_costs_the_next_vessel_lateness_not_a_skipped_deadline():
    T = 0.02
    _, seen, _ = _run(2, 50.0, lambda i, k: 0.012 if (i, k) == (0, 5) else 0.0001, 20)
    # vessel 1's deadline is T/2 = 10 ms after vessel 0's; vessel 0's 6th tick takes 12 ms
    late = [s for s in seen[1] if s[3] > 1e-9]
    assert len(late) == 1 and late[0][0] == 5 and late[0][3] == pytest.approx(0.012 - T / 2 + 0.0, abs=1e-6)
    assert [s[0] for s in seen[1]] == list(range(len(seen[1]))), "late by less than a period: no deadline dropped"


@pytest.mark.parametrize("work", [
    lambda i, k: 0.045 if k == 3 else 0.001,  # one tick runs 2.25 periods: one deadline dropped
    lambda i, k: 0.07 if k % 7 == 2 else 0.003,  # repeated overruns of 3.5 periods
])
def test_one_vessel_alone_sees_exactly_what_wait_next_gives(work):
    """Reference: the same work in FixedRateLoop.wait_next's own loop."""
    c = FakeClock()
    ref = FixedRateLoop(50.0, c, c.sleep)
    expected = []
    for k in range(40):
        tt = ref.wait_next()
        expected.append((tt.tick, tt.deadline_s, tt.start_s, tt.skipped))
        c.t += work(0, k)
    c2 = FakeClock()
    timer = FixedRateLoop(50.0, c2, c2.sleep)
    got = []
    skipped_before = [0]

    def tick(t):
        got.append((t.index, t.deadline_ns * 1e-9, c2.t, timer.skipped_total - skipped_before[0]))
        skipped_before[0] = timer.skipped_total
        c2.t += work(0, len(got) - 1)

    serve([timer], [tick], lambda: len(got) >= 40, clock=c2, sleep=c2.sleep)
    assert [g[0] for g in got] == [e[0] for e in expected]
    assert [g[3] for g in got] == [e[3] for e in expected]
    for g, e in zip(got, expected):
        assert g[1] == pytest.approx(e[1], abs=1e-9) and g[2] == pytest.approx(e[2], abs=1e-9)
    assert timer.overruns == ref.overruns > 0 and timer.skipped_total == ref.skipped_total


def test_take_due_reports_dropped_deadlines_with_the_next_tick():
    c = FakeClock()
    loop = FixedRateLoop(10.0, c, c.sleep)  # T = 0.1 s
    loop.start(c.t)
    assert loop.take_due(c.t).tick == 0
    c.t += 0.35  # overran deadlines 1, 2, 3
    assert loop.take_due(c.t) is None and loop.overruns == 1, "the next deadline still ahead: nothing due"
    assert loop.next_deadline_s == pytest.approx(100.4)
    assert loop.take_due(c.t) is None and loop.overruns == 1, "asking again drops nothing more"
    c.t = 100.4
    t = loop.take_due(c.t)
    assert (t.tick, t.skipped, loop.skipped_total) == (4, 3, 3)


def test_stop_is_seen_within_the_poll_while_idle():
    c = FakeClock()
    timers = [FixedRateLoop(0.1, c, c.sleep)]  # one tick every 10 s
    ticks = []
    stop_at = c.t + 0.35
    serve(timers, [ticks.append], lambda: c.t >= stop_at, clock=c, sleep=c.sleep, poll_s=0.1)
    assert len(ticks) == 1 and c.t == pytest.approx(stop_at + 0.05, abs=0.051), "no 10 s sleep past the stop"


def test_before_names_the_vessel_of_each_tick_and_mismatch_is_refused():
    c = FakeClock()
    timers = [FixedRateLoop(50.0, c, c.sleep) for _ in range(2)]
    names, ran = [], []
    serve(timers, [lambda t: ran.append(0), lambda t: ran.append(1)], lambda: len(ran) >= 6, clock=c, sleep=c.sleep,
          before=names.append)
    assert names == ran == [0, 1, 0, 1, 0, 1]
    with pytest.raises(ValueError, match="2 timers for 1 ticks"):
        serve(timers, [ran.append], lambda: True)
