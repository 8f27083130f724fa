"""The hosted vessels' UDP MAVLink endpoints read by the loop thread (host_many.HostedInput).

Real MavlinkLinks on loopback with no UDP reader threads: frames sent to them arrive in the
thread that waits, to the link they were sent to, screened as a reader thread's would be, and a flooded endpoint neither holds the waiter past its horizon nor starves another.
"""

from __future__ import annotations

import socket
import threading
import time
from collections import Counter

from pymavlink.dialects.v20 import common as mav

from autopilot.frame_screen import ScreenRule
from autopilot.host_many import HostedInput
from autopilot.leader_input import LEADER_MSG_IDS
from autopilot.mavlink_link import DRAIN_FRAMES, MavlinkLink
from autopilot.mavlink_vehicle import VEHICLE_MSG_IDS
from plantproc import free_port


def _frame(msg, src: int) -> bytes:
    return bytes(msg.pack(mav.MAVLink(None, src, 1)))


def _gpi(t_ms: int) -> mav.MAVLink_global_position_int_message:
    return mav.MAVLink_global_position_int_message(t_ms, 594370000, 104790000, 0, 0, 0, 0, 0, 9000)


def _links(n: int):
    ports = [free_port() for _ in range(n)]
    got = [[] for _ in range(n)]
    links = []
    for i, port in enumerate(ports):
        sysid = 2 + i
        link = MavlinkLink(sysid, [f"udpin:127.0.0.1:{port}"], Counter(),
                           screen_rule=ScreenRule(sysid, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=1))
        link.start(lambda m, i=i: got[i].append((m, threading.current_thread().name)), udp_readers=False)
        links.append(link)
    return links, ports, got


def test_frames_reach_their_own_vessel_in_the_waiting_thread():
    links, ports, got = _links(2)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert not [t for t in threading.enumerate() if t.name.startswith("mavlink-rx-")], "no UDP reader threads"
        inputs = HostedInput(links)
        tx.sendto(_frame(_gpi(100), 1), ("127.0.0.1", ports[0]))
        tx.sendto(_frame(_gpi(200), 1), ("127.0.0.1", ports[1]))
        tx.sendto(_frame(_gpi(300), 7), ("127.0.0.1", ports[1]))  # not the leader: screened, never parsed
        tx.sendto(b"\xfd\x09garbage", ("127.0.0.1", ports[1]))
        end = time.monotonic() + 5
        while time.monotonic() < end and not (got[0] and got[1]):
            inputs.wait(0.05)
        inputs.wait(0.05)
        me = threading.current_thread().name
        assert [(m.time_boot_ms, who) for m, who in got[0]] == [(100, me)]
        assert [(m.time_boot_ms, who) for m, who in got[1]] == [(200, me)]
    finally:
        tx.close()
        for link in links:
            link.close()


def test_a_flood_holds_the_waiter_one_drain_at_most_and_starves_no_endpoint():
    links, ports, got = _links(2)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        inputs = HostedInput(links)
        for k in range(100):  # the leader's frames, far more than one drain reads (and fit the socket's buffer)
            tx.sendto(_frame(_gpi(k), 1), ("127.0.0.1", ports[0]))
        tx.sendto(_frame(_gpi(999), 1), ("127.0.0.1", ports[1]))
        time.sleep(0.2)  # all queued in the kernel
        calls = 0
        while not got[1] and calls < 3:
            before = len(got[0])
            inputs.wait(0.05)
            calls += 1
            assert len(got[0]) - before <= DRAIN_FRAMES, "one drain a call per endpoint, bounded"
        assert got[1] and calls <= 2, f"the quiet endpoint read within two waits, not after the flood ({calls})"
        before = len(got[0])
        inputs.drain_cost_s = 1.0  # however dear drains seem
        inputs.wait(0.0)  # the turn after a tick: one endpoint read all the same (ticks behind must not starve input)
        assert 0 < len(got[0]) - before <= DRAIN_FRAMES
        inputs.drain_cost_s = 0.0
        for _ in range(100):  # gaps long enough for a drain: the rest of the flood is read
            inputs.wait(0.002)
        t0 = time.monotonic()
        inputs.wait(0.0005)  # nothing waiting, under a millisecond: slept, not polled for a whole one
        assert time.monotonic() - t0 < 0.05 and [m.time_boot_ms for m, _ in got[0]] == list(range(100))
    finally:
        tx.close()
        for link in links:
            link.close()



def test_a_timed_wait_starts_a_drain_only_in_a_gap_long_enough_for_it():
    """A wait with a deadline ahead reads ready input only while the time left is over
    DRAIN_GUARD times what drains cost (else it would make the tick late); it then sleeps to
    the deadline. The turn after a tick (wait(0)) reads it all the same."""
    links, ports, got = _links(1)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        tx.sendto(_frame(_gpi(7), 1), ("127.0.0.1", ports[0]))
        time.sleep(0.05)  # queued in the kernel
        inputs = HostedInput(links)
        inputs.drain_cost_s = 0.01  # drains cost 10 ms: 4 ms left is no gap for one
        t0 = time.monotonic()
        inputs.wait(0.004)
        waited = time.monotonic() - t0
        assert not got[0] and inputs.deferred == 1, "ready input, no time to read it: put off"
        assert 0.004 <= waited < 0.004 + 0.003, f"slept to the deadline, not polled at once nor past it ({waited})"
        inputs.wait(0.0)
        assert [m.time_boot_ms for m, _ in got[0]] == [7], "the turn after a tick reads it"
        assert 0.0 < inputs.drain_cost_s < 0.01, "the drain's cost measured into the running mean"
        tx.sendto(_frame(_gpi(8), 1), ("127.0.0.1", ports[0]))
        time.sleep(0.05)
        inputs.drain_cost_s = 0.001
        inputs.wait(0.004)  # 4 ms left, drains cost 1 ms: read at once, then the rest waited out
        assert [m.time_boot_ms for m, _ in got[0]] == [7, 8] and inputs.deferred == 1
    finally:
        tx.close()
        for link in links:
            link.close()
