"""zenoh_link.py pieces on a real zenoh session on loopback: own states pulled by the loop
(``pull_state``, host_many.py), and a session close that times out while shutting down."""

from __future__ import annotations

import logging
import threading
import time

import zenoh

from autopilot.zenoh_link import STATE_RING, ZenohLink, close_session, open_session, payload_encoding
from plantproc import free_port


def test_pulled_own_states_arrive_only_when_pulled_in_order_in_the_pulling_thread():
    """zenoh_link.ZenohLink(pull_state=True): the samples wait in a ring of STATE_RING; a pull
    hands them over oldest first in the caller's thread; beyond the ring the oldest go."""
    port = free_port()
    peer = open_session([f"tcp/127.0.0.1:{port}"])
    got = []
    link = ZenohLink(7, f"tcp/127.0.0.1:{port}", "autopilot",
                     lambda s: got.append((s.payload.to_bytes(), threading.current_thread().name)), pull_state=True)
    pub = peer.declare_publisher("usv/7/state", encoding=payload_encoding("VesselState"))
    try:
        end = time.monotonic() + 10
        while time.monotonic() < end and not got:  # until the sessions have met
            pub.put(b"hello")
            time.sleep(0.05)
            link.pull_state()
        got.clear()
        for k in range(3):
            pub.put(bytes([k]))
        time.sleep(0.3)
        assert got == [], "nothing is delivered behind the loop's back"
        link.pull_state()
        me = threading.current_thread().name
        assert got == [(bytes([k]), me) for k in range(3)]
        got.clear()
        for k in range(STATE_RING + 10):
            pub.put(k.to_bytes(2, "big"))
        time.sleep(0.5)
        link.pull_state()
        assert [int.from_bytes(b, "big") for b, _ in got] == list(range(10, STATE_RING + 10)), "the newest kept"
    finally:
        link.close()
        peer.close()


def test_a_close_that_times_out_is_a_warning_not_a_failed_exit(caplog):
    class Slow:
        closed = False

        def close(self):
            self.closed = True
            raise zenoh.ZError("close operation timed out!")

    s = Slow()
    with caplog.at_level(logging.WARNING):
        close_session(s)
    assert s.closed and "zenoh session close: close operation timed out!" in caplog.text
    real = open_session(["tcp/127.0.0.1:0"])
    close_session(real)  # a real one closes quietly
