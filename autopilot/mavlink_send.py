"""The sending side of a vessel's MAVLink link: every message to every endpoint, and a tick's
frames bundled, one datagram (or TCP write) per endpoint.

``send(msg)`` packs once for all endpoints (unsigned: mavlink_frame.py) or once per endpoint
(signed: each signs its own frame), and moves every endpoint's sequence number together. A send
error is logged at debug level: a GCS port that is not there yet must not stop the vessel.
``hold()`` / ``release()``: the frames the holding thread sends in between go out together.
"""

from __future__ import annotations

import logging
import threading

from autopilot.mavlink_frame import pack

log = logging.getLogger("usv-autopilot")

# a held bundle (hold) at most this long: under any path's MTU (IPv6 guarantees 1280), so a
# datagram is never fragmented; a MAVLink 2 frame is at most 280 bytes
MAX_BUNDLE_BYTES = 1200


class Fanout:
    def __init__(self, conns: list) -> None:
        self.conns = conns  # pymavlink endpoints (udp_guard.py may have replaced their write)
        self._lock = threading.Lock()
        self._holder: int | None = None  # the thread whose frames are held (hold), or None
        self._held: dict[object, bytearray] = {}  # endpoint -> its held frames

    def hold(self) -> None:
        """Until ``release``: the frames this thread sends are held, per endpoint, and go out
        together, one datagram (or TCP write) per endpoint of at most MAX_BUNDLE_BYTES. The loop
        holds its tick's frames (the streams that are due, SYSTEM_TIME, STATUSTEXTs), as
        ArduPilot's UDP output bundles its messages: one send a tick instead of one a frame, and
        a receiver woken once (a send costs 55-60 µs of CPU here when the path is cold, 10 µs
        warm). A frame sent meanwhile from another thread (a reader's reply) first sends what
        is held, so every endpoint still gets the frames in sequence order."""
        with self._lock:
            self._flush()
            self._holder = threading.get_ident()

    def release(self) -> None:
        """Send what ``hold`` kept (at once, a datagram per endpoint) and stop holding."""
        with self._lock:
            self._holder = None
            self._flush()

    def send(self, msg) -> None:
        """To every endpoint. Every message goes to all of them, so their sequence numbers move
        together and, unsigned, one packing (mavlink_frame.py) serves all (the relay has one
        endpoint per follower: packing was most of its telemetry cost); signed, each endpoint
        signs its own frame."""
        with self._lock:
            held = self._holder == threading.get_ident()
            if not held and self._holder is not None:
                self._flush()  # the holder's frames first: the wire stays in sequence order
            if self.conns and self.conns[0].mav.signing.sign_outgoing:
                for c in self.conns:
                    self._out(c, msg.pack(c.mav), held)
                return
            buf = pack(msg, self.conns[0].mav) if self.conns else b""
            for c in self.conns:
                self._out(c, buf, held)

    def _out(self, conn, buf: bytes, held: bool) -> None:
        """What pymavlink's MAVLink.send does after packing: write (or hold), then count the frame."""
        if held:
            q = self._held.setdefault(conn, bytearray())
            if q and len(q) + len(buf) > MAX_BUNDLE_BYTES:
                self._write(conn, bytes(q))
                q.clear()
            q += buf
        else:
            self._write(conn, buf)
        m = conn.mav
        m.seq = (m.seq + 1) % 256
        m.total_packets_sent += 1
        m.total_bytes_sent += len(buf)

    def _flush(self) -> None:
        for conn, q in self._held.items():
            if q:
                self._write(conn, bytes(q))
                q.clear()

    @staticmethod
    def _write(conn, buf: bytes) -> None:
        try:
            conn.write(buf)
        except OSError as exc:  # a GCS port that is not there yet: keep flying
            log.debug("mavlink send failed: %s", exc)
