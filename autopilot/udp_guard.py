"""A ``udpin`` MAVLink endpoint that cannot be made into an amplifier or flooded from one source.

pymavlink's UDP server endpoint replies to every address that ever sent it a datagram, for ever
(any datagram, garbage included: 2 000 sources made one vessel send 49 000 datagrams/s), and
parses everything it receives. ``UdpinGuard`` takes over the endpoint's receive and write:

  reply set   only a source that sent a frame that decoded (a known message id, so its CRC,
              and with signing its signature, was checked by the parser) is replied to; at most ``max_clients`` of them, the least
              recently heard evicted first (counted in udpin_evicted); one silent for
              ``client_timeout_s`` gets nothing until it speaks again (a GCS sends HEARTBEAT at
              1 Hz). With no live client the endpoint sends nothing.
  rate limit  a token bucket per source address: ``rate_hz`` datagrams/s sustained, ``burst``
              at once; datagrams beyond it are dropped before they are parsed (counted in
              rate_limited), so one flooding source costs one recvfrom per datagram, not a parse.
  screen      with a ``FrameScreen`` (frame_screen.py), a datagram that is not whole frames or
              holds none this vessel reads is dropped before the parser too; ``screen_udp``
              puts the same screen on a ``udpout`` endpoint (which has no reply set to guard).

A guarded ``recv`` reads on past dropped datagrams and waits (poll) for the next, so a flood
costs recvfrom + a header look per datagram, not a turn of pymavlink's receive loop.

Attribution: a decoded frame is credited to the source of the datagram just read. MAVLink over
UDP carries whole frames per datagram, so this is exact unless one datagram carries several
frames and another source's datagram follows before they are all parsed (then the later source
is credited; it still counts against the same bounded, expiring set).
"""

from __future__ import annotations

import errno
import select
import socket
import time
from collections import Counter, OrderedDict
from dataclasses import dataclass
from typing import Callable

from pymavlink.dialects.v20.common import mavlink_map

from autopilot.frame_screen import FrameScreen

UDP_MAX_DATAGRAM = 65535
READS_PER_CALL = 256  # udpout: dropped datagrams read past in one recv before it returns
WAIT_S = 0.05  # udpin: longest wait in one recv for a datagram worth parsing (the reader checks stop between)


@dataclass(frozen=True)
class UdpinPolicy:
    max_clients: int = 8  # ground stations / peers a vessel answers at once
    client_timeout_s: float = 10.0  # silence after which a client gets no more replies (wall)
    rate_hz: float = 1000.0  # datagrams/s per source: 10x a GCS's busiest burst (mission upload)
    burst: float = 2000.0  # datagrams a source may send at once before rate_hz applies

    def __post_init__(self) -> None:
        if self.max_clients < 1 or not self.client_timeout_s > 0 or not self.rate_hz > 0 or not self.burst >= 1:
            raise ValueError(f"udpin policy: every bound must be positive ({self})")


def _checked(m) -> bool:
    """A frame whose CRC the parser could check: a known message id (an unknown id has no
    CRC_EXTRA, so pymavlink passes it as MAVLink_unknown unchecked), not BAD_DATA."""
    return m.get_msgId() in mavlink_map and m.get_type() != "BAD_DATA"


class UdpinGuard:
    def __init__(self, conn, counters: Counter, policy: UdpinPolicy = UdpinPolicy(),
                 clock: Callable[[], float] = time.monotonic, screen: FrameScreen | None = None) -> None:
        self.conn = conn
        self.counters = counters
        self.policy = policy
        self.clock = clock
        self.screen = screen
        self.clients: OrderedDict[tuple, float] = OrderedDict()  # address -> wall time last heard
        self._buckets: dict[tuple, list[float]] = {}  # address -> [tokens, time]
        self._src: tuple | None = None
        self.wait_s = WAIT_S  # 0: never wait (a host polling its vessels' sockets itself: MavlinkLink.drain)
        self._poll = select.poll()
        self._poll.register(conn.port, select.POLLIN)
        conn.recv = self.recv
        conn.recv_msg = self.recv_msg
        conn.write = self.write

    # --- receive -------------------------------------------------------------------------
    def recv(self, n=None) -> bytes | str:
        """The next datagram worth parsing. Reads on past the ones dropped, and when the socket is
        empty waits for more (poll, at most ``WAIT_S``) rather than returning: pymavlink's receive
        loop then turns once per frame parsed, not once per datagram dropped."""
        deadline = None
        while True:
            try:
                data, addr = self.conn.port.recvfrom(UDP_MAX_DATAGRAM)
            except OSError as exc:
                if exc.errno not in (errno.EAGAIN, errno.EWOULDBLOCK, errno.ECONNREFUSED):
                    raise
                now = time.monotonic()
                deadline = now + self.wait_s if deadline is None else deadline
                if now >= deadline or not self._poll.poll(1e3 * (deadline - now)):
                    return ""
                continue
            if not self._admit(addr):
                self.counters["rate_limited"] += 1
                continue
            if self.screen is not None:
                data = self.screen.admit(data)  # the frames worth parsing, or None
                if data is None:
                    continue
            self._src = addr
            return data

    def _admit(self, addr: tuple) -> bool:
        now = self.clock()
        bucket = self._buckets.get(addr)
        if bucket is None:
            if len(self._buckets) >= 4096:  # a spray of sources: forget the ones idle for a second
                self._buckets = {a: b for a, b in self._buckets.items() if now - b[1] < 1.0}
            bucket = self._buckets[addr] = [self.policy.burst, now]
        bucket[0] = min(self.policy.burst, bucket[0] + (now - bucket[1]) * self.policy.rate_hz)
        bucket[1] = now
        if bucket[0] < 1.0:
            return False
        bucket[0] -= 1.0
        return True

    def recv_msg(self):
        """pymavlink's mavudp.recv_msg, with the source credited once a frame decodes. A bundle's
        frames after the first wait in the parser's buffer: they are parsed before the next
        datagram is waited for (a lockstep watermark, last in its bundle, would wait WAIT_S)."""
        c = self.conn
        c.pre_message()
        m = c.mav.parse_char(b"") if c.mav.buf_len() > 0 else None
        if m is None:
            s = self.recv()
            if len(s) > 0 and c.first_byte:
                c.auto_mavlink_version(s)
            m = c.mav.parse_char(s)
        if m is not None:
            c.post_message(m)
            if self._src is not None and _checked(m):
                self._heard(self._src)
        return m

    def _heard(self, addr: tuple) -> None:
        self.clients[addr] = self.clock()
        self.clients.move_to_end(addr)
        while len(self.clients) > self.policy.max_clients:
            self.clients.popitem(last=False)
            self.counters["udpin_evicted"] += 1

    # --- send ----------------------------------------------------------------------------
    def live_clients(self) -> list[tuple]:
        horizon = self.clock() - self.policy.client_timeout_s
        return [a for a, t in self.clients.items() if t > horizon]

    def write(self, buf) -> None:
        for addr in self.live_clients():
            try:
                self.conn.port.sendto(buf, addr)
            except socket.error:
                pass


def screen_udp(conn, screen: FrameScreen) -> None:
    """The screen on a pymavlink UDP endpoint that is not a server (udpout): its receive reads on
    past the datagrams the screen drops."""
    inner = conn.recv

    def recv(n=None):
        for _ in range(READS_PER_CALL):
            data = inner(n)
            if not data:
                return data
            data = screen.admit(data)  # the frames worth parsing, or None
            if data is not None:
                return data
        return ""

    conn.recv = recv
