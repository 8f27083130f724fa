"""The MAVLink link of one vessel: its endpoints, optional MAVLink 2 signing, one reader thread
per endpoint, and the fan-out of every outgoing message to all endpoints (mavlink_send.py).

Reads:  every endpoint (GCS, peers): each decoded frame from another sysid -> ``on_message(msg)``
Writes: ``send(msg)`` -> every endpoint, ``hold()`` / ``release()`` a tick's frames bundled
        (mavlink_send.py)
Counts: ``counters`` (shared with the vehicle, reported in SYS_STATUS): rejected_input (read
        errors, BAD_DATA frames), unsigned_refused (signing on, unsigned frame of a kind that
        changes state: PARAM_SET, COMMAND_*, SET_MODE, MISSION uploads / clear / set-current,
        SETUP_SIGNING; or that a follower steers by: GLOBAL_POSITION_INT, ATTITUDE, SYSTEM_TIME), handler_errors (``on_message`` raised: logged once with its traceback,
        then counted; the reader thread goes on, so a handler's fault never silences the link)

A ``udpin`` endpoint is guarded (udp_guard.py): it replies only to a bounded, expiring set of
sources that sent a frame that decoded, and drops datagrams beyond a per-source rate before
parsing them (rate_limited, udpin_evicted). Given a ``ScreenRule`` (what the vessel reads, from
whom), every UDP endpoint also drops, before parsing, datagrams that are not whole frames or hold
none it wants: in the kernel where it can (socket_filter.py; kernel_dropped, read at close) and in
Python (frame_screen.py: screened_malformed, ignored_frames). ``set_screen_rule`` replaces the
rule (the leader changed).

Endpoints are pymavlink's (udpin:, udpout:, tcp:, ...), except ``tcpin:HOST:PORT``, a TCP server
(``TcpServer``: one client at a time, as ArduPilot SITL's 5760; the next may connect as soon as the
previous one hung up).

Transport only: what a message means is the vehicle's and the roles' business.
"""

from __future__ import annotations

import os

os.environ.setdefault("MAVLINK20", "1")  # pymavlink picks the wire protocol from this at import: MAVLink 2

import dataclasses
import hashlib
import logging
import threading
import types
from collections import Counter
from pathlib import Path
from typing import Callable

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mav

from autopilot.mavlink_send import Fanout
from autopilot.signing_store import SigningStore
from autopilot.frame_screen import FrameScreen, ScreenRule
from autopilot.socket_filter import attach, kernel_drops
from autopilot.udp_guard import UdpinGuard, UdpinPolicy, screen_udp

log = logging.getLogger("usv-autopilot")

# With signing on, these are refused unless signed: what changes the vessel's state, and the
# telemetry a follower steers by (the leader's position, attitude and lockstep watermark: a vessel
# with a key signs everything it sends, so in a signed formation an unsigned fix is a spoof, refused
# before the plausibility gate, which a spoofer could otherwise hold in a disagreement failsafe).
# Other telemetry and reads pass unsigned: an unsigned GCS still sees the vessel.
DRAIN_FRAMES = 16  # frames one drain() reads at most before its caller looks at the clock again
UNSIGNED_REFUSED = {mav.MAVLINK_MSG_ID_PARAM_SET, mav.MAVLINK_MSG_ID_COMMAND_LONG, mav.MAVLINK_MSG_ID_COMMAND_INT,
                    mav.MAVLINK_MSG_ID_SETUP_SIGNING, mav.MAVLINK_MSG_ID_SET_MODE, mav.MAVLINK_MSG_ID_MISSION_COUNT,
                    mav.MAVLINK_MSG_ID_MISSION_ITEM, mav.MAVLINK_MSG_ID_MISSION_ITEM_INT,
                    mav.MAVLINK_MSG_ID_MISSION_CLEAR_ALL, mav.MAVLINK_MSG_ID_MISSION_SET_CURRENT,
                    mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mav.MAVLINK_MSG_ID_ATTITUDE, mav.MAVLINK_MSG_ID_SYSTEM_TIME}


def check_signature_first(mav_obj, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
    """MAVLink 2 signature check in the spec's order, replacing pymavlink's ``check_signature``,
    which stores the frame's timestamp for its stream *before* checking the signature (so one
    wrong-key frame with a far-future timestamp blocked every later good frame of that stream) and
    logs every bad frame at INFO. Here the signature comes first; only an authentic frame moves
    its (link id, system, component) stream's timestamp, in the vessel's one ``SigningStore``
    (signing_store.py: shared by every endpoint, persisted; a memory-only one for a parser set up
    without it); a replay (timestamp not newer) and a new stream more than a minute
    behind are refused; nothing is logged (pymavlink counts them)."""
    signing = mav_obj.signing
    h = hashlib.new("sha256")
    h.update(signing.secret_key)
    h.update(msgbuf[:-6])
    if h.digest()[:6] != bytes(msgbuf[-6:]):
        return False
    tlow, thigh = mav_obj.mav_sign_unpacker.unpack(msgbuf[-12:-6])
    timestamp = tlow + (thigh << 32)  # 10 us units since 2015
    stream = (msgbuf[-13], src_system, src_component)
    store = getattr(mav_obj, "signing_store", None)
    if store is None:  # a parser without the vessel's store: a memory-only one from its own clock
        store = mav_obj.signing_store = SigningStore(None, now=signing.timestamp)
    return store.accept(stream, timestamp)


def load_signing_key(path) -> bytes:
    """32-byte MAVLink 2 secret: 64 hex characters, 32 raw bytes, or a passphrase (SHA-256 of it,
    as MAVProxy's `signing setup PASSPHRASE` does)."""
    raw = Path(path).read_bytes()
    text = raw.strip()
    if len(text) == 64:
        try:
            return bytes.fromhex(text.decode())
        except (ValueError, UnicodeDecodeError):
            pass
    if len(raw) == 32:
        return raw
    return hashlib.sha256(text).digest()


class TcpServer(mavutil.mavtcpin):
    """pymavlink's tcpin, but a client that hung up (a read of 0 bytes, or a reset) is dropped at
    once and the server listens again; pymavlink's kept reading the closed socket until a later
    send happened to fail (its reader thread spinning meanwhile: 0.29 s of CPU per second measured
    with nothing sent, 0.002 s here)."""

    def recv(self, n=None):
        if self.port is None:
            return super().recv(n)  # accept a waiting client (and read), or nothing
        try:
            data = self.port.recv(self.mav.bytes_needed() if n is None else n)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:
            self.port.close()
            self.port, self.fd = None, self.listen.fileno()
        return data


class MavlinkLink:
    def __init__(self, sysid: int, endpoints: list[str], counters: Counter,
                 signing_key_file: str | Path | None = None, signing_state_file: Path | None = None,
                 udpin_policy: UdpinPolicy = UdpinPolicy(), screen_rule: ScreenRule | None = None) -> None:
        self.sysid = sysid
        self.endpoints = list(endpoints)
        self.counters = counters
        mavutil.set_dialect("common")
        self.conns = [TcpServer(ep[len("tcpin:"):], source_system=sysid, source_component=1)
                      if ep.startswith("tcpin:") else
                      mavutil.mavlink_connection(ep, source_system=sysid, source_component=1, dialect="common")
                      for ep in endpoints]
        self.screen = FrameScreen(screen_rule, counters) if screen_rule is not None else None
        self._udp = [c for c in self.conns if isinstance(c, mavutil.mavudp)]
        self.guards = [UdpinGuard(c, counters, udpin_policy, screen=self.screen) for c in self._udp if c.udp_server]
        if self.screen is not None:
            for c in self._udp:
                if not c.udp_server:
                    screen_udp(c, self.screen)
        self.fanout = Fanout(self.conns)
        self.send, self.hold, self.release = self.fanout.send, self.fanout.hold, self.fanout.release
        self._stop = threading.Event()
        self._readers: list[threading.Thread] = []
        self._on_message: Callable[[object], None] | None = None
        self.signing_store: SigningStore | None = None
        if signing_key_file is not None:
            key = load_signing_key(signing_key_file)  # never logged
            self.signing_store = SigningStore(signing_state_file)
            for c in self.conns:
                c.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=self._allow_unsigned)
                c.mav.signing.timestamp = max(c.mav.signing.timestamp, self.signing_store.timestamp)  # never go back
                c.mav.signing_store = self.signing_store
                c.mav.check_signature = types.MethodType(check_signature_first, c.mav)
            log.info("MAVLink 2 signing on (key from %s)", signing_key_file)
        if self.screen is not None:
            self.set_screen_rule(screen_rule)  # after signing: a signed link reads some ids only signed

    def start(self, on_message: Callable[[object], None], udp_readers: bool = True) -> None:
        """A reader thread per endpoint; with ``udp_readers`` False none for the UDP ones, which
        the caller then reads with ``drain`` when ``udp_fds`` are readable (host_many.py: one
        thread polls every hosted vessel's sockets instead of a thread each waking at once)."""
        self._on_message = on_message
        conns = self.conns if udp_readers else [c for c in self.conns if c not in self._udp]
        if not udp_readers:
            for g in self.guards:
                g.wait_s = 0.0
        self._readers = [threading.Thread(target=self._reader, args=(c,), daemon=True,
                                          name=f"mavlink-rx-{self.sysid}") for c in conns]
        for r in self._readers:
            r.start()

    def udp_fds(self) -> dict[int, object]:
        """File descriptor -> UDP endpoint, for a caller that reads them (``start(udp_readers=False)``)."""
        return {c.port.fileno(): c for c in self._udp}

    def drain(self, conn) -> None:
        """The frames waiting on one UDP endpoint, without blocking; at most DRAIN_FRAMES a call
        (the caller's poll says when there are more), so a flood cannot hold its thread."""
        for _ in range(DRAIN_FRAMES):
            try:
                msg = conn.recv_match(blocking=False)
            except Exception as exc:  # noqa: BLE001 - socket errors, malformed frames
                self.counters["rejected_input"] += 1
                log.debug("mavlink read error: %s", exc)
                continue
            if msg is None:
                return
            self._handle(msg)

    def set_screen_rule(self, rule: ScreenRule) -> None:
        """What the vessel reads, from whom: in Python at once, in the kernel on every UDP socket."""
        if self.screen is None:
            raise ValueError("this link was made without a screen rule")
        if self.signing_store is not None:  # signed: what UNSIGNED_REFUSED names is read only signed
            rule = dataclasses.replace(rule, signed_only=frozenset(UNSIGNED_REFUSED))
        self.screen.rule = rule
        for c in self._udp:
            attach(c.port, rule)  # False where the kernel has no socket filters: the Python screen then does it all

    def _reader(self, conn) -> None:
        while not self._stop.is_set():
            try:
                msg = conn.recv_match(blocking=True, timeout=0.2)
            except Exception as exc:  # noqa: BLE001 - socket errors, malformed frames
                self.counters["rejected_input"] += 1
                log.debug("mavlink read error: %s", exc)
                continue
            if msg is not None:
                self._handle(msg)

    def _handle(self, msg) -> None:
        if msg.get_type() == "BAD_DATA":
            self.counters["rejected_input"] += 1
            return
        if msg.get_srcSystem() == self.sysid:
            return
        try:
            self._on_message(msg)
        except Exception:  # noqa: BLE001 - a handler's bug must not take the link down with it
            self.counters["handler_errors"] += 1
            if self.counters["handler_errors"] == 1:  # the first with its traceback, then counted only
                log.exception("handling %s failed; the link goes on (further failures counted)", msg.get_type())

    def _allow_unsigned(self, mav_obj, msg_id: int) -> bool:
        """With signing on, what UNSIGNED_REFUSED names is refused unsigned (and counted); the rest passes."""
        if msg_id in UNSIGNED_REFUSED:
            self.counters["unsigned_refused"] += 1
            return False
        return True

    def close(self) -> None:
        """Stop the readers (each wakes within 0.2 s) and close the endpoints."""
        self._stop.set()
        for r in self._readers:
            if r.is_alive():
                r.join(timeout=1.0)
        self.counters["kernel_dropped"] = sum(kernel_drops(c.port) for c in self._udp)
        for c in self.conns:
            c.close()
        if self.signing_store is not None:
            self.signing_store.save()
