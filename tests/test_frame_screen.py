"""The screen in front of the MAVLink parser (frame_screen.py) and its kernel twin
(socket_filter.py): what they drop and keep, that the two agree frame for frame on the
reliability suite's fuzzed traffic through a real socket, and that a real link under fuzz still
delivers every wanted frame."""

from __future__ import annotations

import hashlib
import os
import socket
import time
from collections import Counter

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mav

from autopilot.frame_screen import FrameScreen, ScreenRule, frames_of
from autopilot.leader_input import LEADER_MSG_IDS
from autopilot.mavlink_link import MavlinkLink
from autopilot.mavlink_vehicle import VEHICLE_MSG_IDS
from autopilot.socket_filter import attach, kernel_drops
from mavlink_fuzz import frames

FOLLOWER = ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=1)


def _frame(msg, sysid: int, mav1: bool = False) -> bytes:
    enc = mav.MAVLink(None, srcSystem=sysid, srcComponent=1)
    if mav1:
        enc.WIRE_PROTOCOL_VERSION = "1.0"
    return bytes(msg.pack(enc))


def _gpi(t_ms: int = 1):
    return mav.MAVLink_global_position_int_message(t_ms, 473_977_418, 85_455_939, 0, 0, 100, 0, 0, 0)


HEARTBEAT = mav.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)
STATUSTEXT = mav.MAVLink_statustext_message(6, b"hello", 0, 0)  # read by no vessel


def test_whole_frames_are_walked_and_anything_else_is_malformed():
    hb, pos = _frame(HEARTBEAT, 255), _frame(_gpi(), 1)
    assert frames_of(hb) == [(0, 255, False)]
    assert frames_of(hb + pos) == [(0, 255, False), (33, 1, False)]
    assert frames_of(_frame(HEARTBEAT, 255, mav1=True)) == [(0, 255, False)]
    assert frames_of(hb[:-1]) is None  # truncated
    assert frames_of(hb + b"\x00") is None  # trailing byte
    assert frames_of(b"\x00" + hb) is None  # no magic first
    bad_flag = bytearray(hb)
    bad_flag[2] |= 0x02  # an incompatibility flag MAVLink 2 does not define: the spec drops the frame
    assert frames_of(bytes(bad_flag)) is None
    assert frames_of(b"") is None


def test_the_rule_keeps_what_the_vessel_reads_from_whom_it_reads_it():
    c = Counter()
    s = FrameScreen(FOLLOWER, c)
    assert s.admit(_frame(HEARTBEAT, 255))  # a ground station
    assert s.admit(_frame(_gpi(), 1))  # the leader's position
    assert not s.admit(_frame(_gpi(), 3))  # another vessel's position: nobody here reads it
    assert not s.admit(_frame(HEARTBEAT, 2))  # our own echo
    assert not s.admit(_frame(STATUSTEXT, 255))
    assert s.admit(_frame(STATUSTEXT, 255) + _frame(HEARTBEAT, 255)) == _frame(HEARTBEAT, 255)  # a bundle: its wanted frame
    assert not s.admit(b"\xfd\x01")
    flipped = bytearray(_frame(HEARTBEAT, 255))
    flipped[12] ^= 0x04  # a payload bit: the CRC no longer matches
    assert not s.admit(bytes(flipped))
    assert c == Counter(ignored_frames=4, rejected_input=2, screened_malformed=1, screened_bad_crc=1)
    s.rule = ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=3)  # FOLL_SYSID = 3
    assert s.admit(_frame(_gpi(), 3)) and not s.admit(_frame(_gpi(), 1))


def test_a_signed_vessel_screens_out_unsigned_commands_and_leader_fixes_and_counts_them(tmp_path):
    """Signing on, the ids the link refuses unsigned (commands, parameter sets, leader telemetry)
    are read only signed: the screen refuses an unsigned one before the parser (counted as the
    parser would, unsigned_refused) and passes a signed one to the parser, which checks it."""
    key = tmp_path / "key"
    key.write_text("correct horse battery staple\n")
    counters = Counter()
    link = MavlinkLink(2, ["udpin:127.0.0.1:0"], counters, signing_key_file=key, screen_rule=FOLLOWER)
    try:
        s = link.screen
        assert mav.MAVLINK_MSG_ID_PARAM_SET in s.rule.signed_only and mav.MAVLINK_MSG_ID_HEARTBEAT not in s.rule.signed_only
        param_set = _frame(mav.MAVLink_param_set_message(2, 1, b"FORM_DIST_M", 7.0, 9), 255)
        assert not s.admit(param_set) and not s.admit(_frame(_gpi(), 1))
        assert counters["unsigned_refused"] == 2 and counters["ignored_frames"] == 0
        signer = mav.MAVLink(None, 255, 190)  # a GCS with the key
        signer.signing.secret_key = hashlib.sha256(b"correct horse battery staple").digest()
        signer.signing.sign_outgoing, signer.signing.timestamp = True, 1
        signed = bytes(mav.MAVLink_param_set_message(2, 1, b"FORM_DIST_M", 7.0, 9).pack(signer))
        assert signed[2] & 0x01 and s.admit(signed)  # to the parser, which checks the signature
        assert s.admit(_frame(HEARTBEAT, 255))  # telemetry and reads pass unsigned
        link.set_screen_rule(ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=3))  # a new leader
        assert s.rule.signed_only and not s.admit(_frame(_gpi(), 3))
    finally:
        link.close()
    unsigned_link = MavlinkLink(2, ["udpin:127.0.0.1:0"], Counter(), screen_rule=FOLLOWER)
    try:
        assert not unsigned_link.screen.rule.signed_only and unsigned_link.screen.admit(_frame(_gpi(), 1))
    finally:
        unsigned_link.close()


def _bound_socket() -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    sock.settimeout(5.0)  # the marker always comes
    return sock


def _first_frame_size(d: bytes) -> int:
    if d[:1] == b"\xfd" and len(d) >= 3:
        return 12 + d[1] + (13 if d[2] & 1 else 0)
    if d[:1] == b"\xfe" and len(d) >= 2:
        return 8 + d[1]
    return len(d)


_MARK = iter(range(1, 1 << 31))


def _passes(rx: socket.socket, tx: socket.socket, datagram: bytes) -> bool:
    """Whether the datagram reaches the socket: it is sent, then a marker every rule keeps (a
    ground station's HEARTBEAT, numbered); what arrives before the marker passed."""
    marker = _frame(mav.MAVLink_heartbeat_message(6, 8, 0, next(_MARK), 4, 3), 255)
    tx.sendto(datagram, rx.getsockname())
    tx.sendto(marker, rx.getsockname())
    passed = False
    while (got := rx.recv(65535)) != marker:
        passed = passed or got == datagram
    return passed


def test_the_kernel_filter_decides_every_fuzzed_single_frame_datagram_as_the_python_rule_does():
    rx, tx = _bound_socket(), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        if not attach(rx, FOLLOWER):
            pytest.skip("socket filters (SO_ATTACH_FILTER) are not available on this kernel")
        pool = frames(seed=11, count=3000, src_sysids=(255, 1, 2, 3), target_sysids=(0, 2, 3))
        pool += [_frame(_gpi(), 1), _frame(HEARTBEAT, 255, mav1=True), _frame(_gpi(), 1, mav1=True)]
        disagree, kept, tried = [], 0, 0
        for d in pool:
            if len(d) > _first_frame_size(d):
                continue  # several frames or trailing bytes: the kernel passes them to the Python screen by design
            k = _passes(rx, tx, d)
            kept, tried = kept + k, tried + 1
            f = frames_of(d)  # the kernel's part of the rule: whole frames, read from this sender
            if k != (f is not None and any(FOLLOWER.reads(m, sid) for m, sid, _ in f)):
                disagree.append(d[:12].hex())
        assert not disagree, disagree[:5]
        assert tried > len(pool) * 0.8 and 50 < kept < tried // 5  # it both keeps (the wanted ids) and drops
        assert kernel_drops(rx) == tried - kept
    finally:
        rx.close()
        tx.close()


def test_the_kernel_filter_follows_a_new_leader_and_passes_bundles_on():
    rx, tx = _bound_socket(), socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        if not attach(rx, FOLLOWER):
            pytest.skip("socket filters (SO_ATTACH_FILTER) are not available on this kernel")
        assert _passes(rx, tx, _frame(_gpi(), 1)) and not _passes(rx, tx, _frame(_gpi(), 3))
        assert attach(rx, ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=3))  # replaces it
        assert _passes(rx, tx, _frame(_gpi(), 3)) and not _passes(rx, tx, _frame(_gpi(), 1))
        assert _passes(rx, tx, _frame(STATUSTEXT, 255) + _frame(HEARTBEAT, 255))  # the Python screen decides
        signed = bytearray(_frame(HEARTBEAT, 255))
        signed[2] |= 0x01
        assert _passes(rx, tx, bytes(signed) + bytes(13))  # a signed frame's 13 bytes are counted in its size
        assert not _passes(rx, tx, bytes(signed))  # ... and without them it is truncated
    finally:
        rx.close()
        tx.close()


def test_a_screened_link_under_fuzz_delivers_every_leader_fix_and_counts_the_rest():
    """A real follower link (udpin, as its leader port) takes 20 000 fuzzed datagrams at ~10 000/s
    interleaved with 200 of the leader's fixes: every fix arrives, parsed frames are a small part
    of the flood, and every drop is counted (in the kernel or by the Python screen)."""
    port_probe = _bound_socket()
    port = port_probe.getsockname()[1]
    port_probe.close()
    counters, got = Counter(), []
    link = MavlinkLink(2, [f"udpin:127.0.0.1:{port}"], counters, screen_rule=FOLLOWER)
    link.start(got.append)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    pool = frames(seed=5, count=4000, src_sysids=(255, 1, 3), target_sysids=(0, 2, 3))
    try:
        t0 = time.monotonic()
        for i in range(20_000):
            tx.sendto(pool[i % len(pool)], ("127.0.0.1", port))
            if i % 100 == 0:
                tx.sendto(_frame(_gpi(i // 100 + 1), 1), ("127.0.0.1", port))
            ahead = (i + 1) / 10_000 - (time.monotonic() - t0)
            if ahead > 0.002:
                time.sleep(ahead)
        time.sleep(0.5)
    finally:
        link.close()
        tx.close()
    fixes = [m.time_boot_ms for m in got if m.get_type() == "GLOBAL_POSITION_INT" and m.get_srcSystem() == 1
             and m.lat == 473_977_418]
    assert fixes == list(range(1, 201))
    assert len(got) < 20_000 * 0.1  # the parser saw the wanted few, not the flood
    screened = counters["kernel_dropped"] + counters["ignored_frames"] + counters["screened_malformed"]
    assert screened > 20_000 * 0.85
