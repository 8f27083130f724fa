"""A tick's MAVLink frames leave bundled, one datagram per endpoint (mavlink_link.py ``hold``):
in sequence order, split below the MTU, the frames of other threads never reordered; a receiver's
screen passes its parser only the frames it reads (frame_screen.py); and a real lockstep swarm's
vessels send their ticks that way to a ground station's socket, every frame whole and in order."""

from __future__ import annotations

import os
import socket
import subprocess
import threading
from collections import Counter, defaultdict

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import common as mav

from autopilot.frame_screen import FrameScreen, ScreenRule, frames_of
from autopilot.leader_input import LEADER_MSG_IDS
from autopilot.mavlink_link import MavlinkLink
from autopilot.mavlink_send import MAX_BUNDLE_BYTES
from autopilot.mavlink_vehicle import VEHICLE_MSG_IDS
from conftest import ROOT
from plantproc import free_port, tcp_base_port

SYSTEM_TIME = mav.MAVLINK_MSG_ID_SYSTEM_TIME


def _bound() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    s.bind(("127.0.0.1", 0))
    s.settimeout(1.0)
    return s


def _pending(sock: socket.socket) -> list[bytes]:
    """Every datagram waiting on sock now."""
    out = []
    sock.setblocking(False)
    try:
        while True:
            out.append(sock.recv(65535))
    except BlockingIOError:
        return out
    finally:
        sock.settimeout(1.0)


def _seqs(datagram: bytes) -> list[int]:
    """MAVLink 2 sequence numbers of a datagram's frames (unsigned frames: 12 bytes + payload)."""
    out, i = [], 0
    while i < len(datagram):
        out.append(datagram[i + 4])
        i += 12 + datagram[i + 1]
    return out


def _text(i: int):
    return mav.MAVLink_statustext_message(mav.MAV_SEVERITY_INFO, f"frame {i:02d} of a long bundle".encode(), 0, 0)


def test_held_frames_leave_as_one_datagram_per_endpoint_in_sequence_order():
    a, b = _bound(), _bound()
    link = MavlinkLink(7, [f"udpout:127.0.0.1:{a.getsockname()[1]}", f"udpout:127.0.0.1:{b.getsockname()[1]}"],
                       Counter())
    try:
        link.hold()
        for i in range(3):
            link.send(_text(i))
        assert _pending(a) == [] and _pending(b) == [], "held until released"
        link.release()
        (da,), (db,) = _pending(a), _pending(b)
        assert da == db and frames_of(da) == [(mav.MAVLINK_MSG_ID_STATUSTEXT, 7, False)] * 3
        assert _seqs(da) == [0, 1, 2]
        link.send(_text(3))  # not held: at once, a datagram of its own
        assert [_seqs(d) for d in _pending(a)] == [[3]]

        link.hold()  # another thread sends while the loop holds: the held frames go out first
        link.send(_text(4))
        t = threading.Thread(target=link.send, args=(_text(5),))
        t.start()
        t.join()
        link.send(_text(6))
        link.release()
        assert [_seqs(d) for d in _pending(a)] == [[4], [5], [6]]

        link.hold()  # more than fits under the MTU: split, every datagram whole frames, in order
        for i in range(40):
            link.send(_text(i))
        link.release()
        got = _pending(a)
        assert len(got) >= 2 and all(len(d) <= MAX_BUNDLE_BYTES and frames_of(d) for d in got)
        assert [s for d in got for s in _seqs(d)] == list(range(7, 47))
        assert [m.text for d in got for m in mav.MAVLink(None).parse_buffer(d)] == \
               [f"frame {i:02d} of a long bundle" for i in range(40)]
    finally:
        link.close()
        a.close()
        b.close()


def _frame(msg, sysid: int, signer=None) -> bytes:
    return bytes(msg.pack(signer or mav.MAVLink(None, srcSystem=sysid, srcComponent=1)))


def test_the_screen_passes_the_parser_only_the_frames_of_a_bundle_it_reads():
    """A relay's tick (SYS_STATUS, GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD, SYSTEM_TIME in one
    datagram): a follower's parser gets the three it steers by, in order, and nothing else; a
    frame with a bad CRC is dropped alone; each frame left out is counted once."""
    sys_status = mav.MAVLink_sys_status_message(0, 0, 0, 500, 12000, -1, -1, 0, 0, 0, 0, 0, 0)
    gpi = mav.MAVLink_global_position_int_message(1000, 594_370_000, 104_790_000, 0, 0, 200, 0, 0, 9000)
    att = mav.MAVLink_attitude_message(1000, 0.0, 0.0, 1.57, 0.0, 0.0, 0.01)
    hud = mav.MAVLink_vfr_hud_message(2.0, 2.0, 90, 10, 0.0, 0.0)
    st = mav.MAVLink_system_time_message(0, 1000)
    enc = mav.MAVLink(None, srcSystem=1, srcComponent=1)  # one sender: consecutive sequence numbers
    parts = [_frame(m, 1, enc) for m in (sys_status, gpi, att, hud, st)]
    counters = Counter()
    screen = FrameScreen(ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=1), counters)
    kept = screen.admit(b"".join(parts))
    assert kept == parts[1] + parts[2] + parts[4]
    assert [m.get_type() for m in mav.MAVLink(None).parse_buffer(kept)] == ["GLOBAL_POSITION_INT", "ATTITUDE",
                                                                           "SYSTEM_TIME"]
    assert counters == Counter(ignored_frames=2)
    assert screen.admit(parts[1] + parts[2] + parts[4]) == parts[1] + parts[2] + parts[4], "all wanted: as it came"
    bad = bytearray(parts[1])
    bad[14] ^= 0x01  # a bit of the position: its CRC fails
    assert screen.admit(bytes(bad) + parts[4]) == parts[4]
    assert counters == Counter(ignored_frames=2, rejected_input=1, screened_bad_crc=1)
    assert screen.admit(parts[0] + parts[3]) is None and counters["ignored_frames"] == 4

    signer = mav.MAVLink(None, srcSystem=1, srcComponent=1)  # a signed frame keeps its signature
    signer.signing.secret_key, signer.signing.sign_outgoing, signer.signing.timestamp = bytes(32), True, 1
    signed_gpi = _frame(gpi, 1, signer)
    assert signed_gpi[2] & 0x01 and screen.admit(parts[0] + signed_gpi + parts[3]) == signed_gpi


def test_a_bundles_frames_are_all_read_before_the_next_datagram_is_waited_for():
    """A vessel's udpin endpoint (guarded, screened) given one bundle reads all its frames at
    once: the last one (a lockstep watermark) must not wait for a datagram that may never come."""
    link = MavlinkLink(2, ["udpin:127.0.0.1:0"], Counter(),
                       screen_rule=ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, leader_sysid=1))
    conn = link.conns[0]
    link.guards[0].wait_s = 30.0  # a wait for the next datagram would outlast the join below
    enc = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    bundle = b"".join(_frame(m, 1, enc) for m in (
        mav.MAVLink_global_position_int_message(1000, 594_370_000, 104_790_000, 0, 0, 200, 0, 0, 9000),
        mav.MAVLink_attitude_message(1000, 0.0, 0.0, 1.57, 0.0, 0.0, 0.01), mav.MAVLink_system_time_message(0, 1000)))
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.extend(conn.recv_msg().get_type() for _ in range(3)), daemon=True)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        reader.start()
        tx.sendto(bundle, conn.port.getsockname())
        reader.join(5.0)
        assert got == ["GLOBAL_POSITION_INT", "ATTITUDE", "SYSTEM_TIME"]
    finally:
        tx.close()
        link.close()


def test_a_lockstep_swarm_sends_each_tick_as_one_datagram_with_the_watermark_last(tmp_path):
    """A real lockstep swarm (plant, relay, two followers) with a ground station's socket on its
    GCS port: every datagram is whole frames of one vessel, each vessel's sequence numbers run on
    without a gap across its datagrams, SYSTEM_TIME (the lockstep watermark) is always the last
    frame of its datagram and the due streams ride with it; the followers, which read the relay's
    bundles through their screens, hold the formation."""
    gcs = _bound()
    gcs.settimeout(0.2)
    got: list[bytes] = []
    stop = threading.Event()

    def listen() -> None:
        while not stop.is_set():
            try:
                got.append(gcs.recv(65535))
            except socket.timeout:
                pass

    reader = threading.Thread(target=listen, daemon=True)
    reader.start()
    log = tmp_path / "run"
    argv = [str(ROOT / "deploy" / "sitl" / "swarm.sh"), "--lockstep", "--duration", "40", "--log-dir", str(log),
            "--gcs-port", str(gcs.getsockname()[1]), "--zenoh-port", str(free_port()), "--tcp-port",
            str(tcp_base_port()), "--peer-base-port", str(24000 + (os.getpid() % 500) * 40)]
    try:
        p = subprocess.run(argv, capture_output=True, text=True, timeout=180)
    finally:
        stop.set()
        reader.join()
        gcs.close()
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-3000:]
    rows = [line.split() for line in p.stdout.splitlines() if line.strip() and line.split()[0].isdigit()]
    assert [r[0] for r in rows] == ["2", "3"] and all(r[-1] == "yes" for r in rows), p.stdout

    per_vessel: dict[int, list[list[tuple[int, int, bool]]]] = defaultdict(list)
    for d in got:
        frames = frames_of(d)
        assert frames is not None, d[:40]
        assert len({s for _, s, _ in frames}) == 1, "one vessel's frames a datagram"
        per_vessel[frames[0][1]].append(frames)
        assert all(m.get_type() != "BAD_DATA" for m in mav.MAVLink(None).parse_buffer(d))
    assert set(per_vessel) == {1, 2, 3}
    for sysid, datagrams in per_vessel.items():
        seqs = [s for d in got if d[5] == sysid for s in _seqs(d)]
        assert all((b - a) % 256 == 1 for a, b in zip(seqs, seqs[1:])), f"vessel {sysid}: a frame missing or out of order"
        with_time = [d for d in datagrams if any(m == SYSTEM_TIME for m, _, _ in d)]
        assert len(with_time) >= 1950, f"vessel {sysid}: {len(with_time)} ticks of 2000 seen"  # 40 s at 50 Hz
        assert all(d[-1][0] == SYSTEM_TIME and [m for m, _, _ in d].count(SYSTEM_TIME) == 1 for d in with_time)
        bundled = [d for d in with_time if len(d) > 1]
        assert len(bundled) >= len(with_time) // 5 - 2, f"vessel {sysid}: the 10 Hz streams ride with the watermark"
        assert any({mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, mav.MAVLINK_MSG_ID_ATTITUDE} <= {m for m, _, _ in d}
                   for d in bundled)
