"""sitl_plant/process/state_outbox.py: a state tick's states put in order, within the time given,
the rest before the next deadlines, and none left behind by the next state tick."""

from sitl_plant.process.state_outbox import PUT_GUARD_S, StateOutbox


class Clock:
    """Each reading advances by one put's cost: the outbox reads the clock once per put."""

    def __init__(self, put_cost_s: float) -> None:
        self.t, self.cost = 0.0, put_cost_s

    def __call__(self) -> float:
        now = self.t
        self.t += self.cost
        return now


class Pub:
    def __init__(self, vid: int, log: list) -> None:
        self.vid, self.log = vid, log

    def put(self, payload: bytes) -> None:
        self.log.append((self.vid, payload))


def _tick(log, n, label):
    return [(Pub(v, log), f"{label}{v}".encode()) for v in range(n)]


def test_puts_in_order_only_while_there_is_time():
    log: list = []
    clock = Clock(1e-4)
    box = StateOutbox({}, 0.01, clock)
    box.replace(_tick(log, 100, "a"))
    box.put_until(2e-3)  # 0.1 ms a put: 2 ms less the guard
    first = len(log)
    assert first == round((2e-3 - PUT_GUARD_S) / 1e-4)
    box.put_until(clock.t - 1.0)  # a deadline already past: nothing
    assert len(log) == first
    box.put_until(float("inf"))
    assert [v for v, _ in log] == list(range(100)) and len(box) == 0
    assert box.late == box.late_ticks == 0


def test_states_left_at_the_next_state_tick_go_out_first_and_are_counted():
    log: list = []
    clock = Clock(1e-4)
    box = StateOutbox({}, 0.01, clock)
    box.replace(_tick(log, 50, "a"))
    box.put_until(clock.t + 1e-3)
    put_in_time = len(log)
    assert 0 < put_in_time < 50
    assert box.replace(_tick(log, 50, "b")) == 50 - put_in_time  # no gaps left: put now, before the new ones
    assert [p for _, p in log] == [f"a{v}".encode() for v in range(50)]
    assert (box.late, box.late_ticks, len(box)) == (50 - put_in_time, 1, 50)
    box.put_until(float("inf"))
    assert [p for _, p in log[50:]] == [f"b{v}".encode() for v in range(50)]
    assert box.replace(_tick(log, 50, "c")) == 0 and box.late_ticks == 1
