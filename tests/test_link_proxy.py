"""The leader-link proxy on real UDP: decimation to rate_hz, the seeded Gilbert-Elliott losses
(the very messages the model predicts), the latency, and everything else passed untouched."""

import socket
import subprocess
import sys
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav

from plantproc import _wait_line, free_port, stop
from sitl_plant.impairments import ImpairmentError
from sitl_plant.physics.radio import GilbertElliott
from sitl_plant.process.link_proxy import parse_link_spec

SEND_HZ, SECONDS = 50.0, 12.0
SPEC = "loss=0.2,latency_ms=100,rate_hz=5,burst=2,seed=31"


def test_spec_parsing_and_errors():
    cfg = parse_link_spec(SPEC)
    assert (cfg.loss, cfg.latency_s, cfg.rate_hz, cfg.burst_len, cfg.seed) == (0.2, 0.1, 5.0, 2.0, 31)
    for bad in ("loss=1.5", "rate=5", "latency_ms=abc", "burst=0.5"):
        with pytest.raises(ImpairmentError):
            parse_link_spec(bad)


@pytest.mark.parametrize("bundled", [False, True], ids=["a-frame-a-datagram", "bundled"])
def test_proxy_decimates_drops_the_predicted_messages_and_delays_them(bundled):
    """Bundled: the leader sends each tick's position and heartbeat in one datagram, as a vessel's
    loop does (mavlink_link.py hold); the proxy still decides each position alone and passes the
    heartbeats at once, unthinned."""
    listen, to = free_port(), free_port()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", to))
    rx.settimeout(0.01)
    proxy = subprocess.Popen([sys.executable, "-m", "sitl_plant.process.link_proxy", "--listen", f"127.0.0.1:{listen}",
                              "--to", f"127.0.0.1:{to}", "--leader", "1", "--spec", SPEC, "--index", "1"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    _wait_line(proxy, "ready", 30)
    tx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    leader, other = mav.MAVLink(None, srcSystem=1), mav.MAVLink(None, srcSystem=9)
    got, hb = [], 0
    t0 = time.monotonic()
    parser = mav.MAVLink(None)
    try:
        for n in range(int(SECONDS * SEND_HZ)):
            while time.monotonic() < t0 + n / SEND_HZ:
                try:
                    data = rx.recv(65536)
                except socket.timeout:
                    continue
                for m in parser.parse_buffer(data) or []:
                    if m.get_type() == "GLOBAL_POSITION_INT":
                        got.append((m.time_boot_ms // 20, time.monotonic() - t0))
                    elif m.get_type() == "HEARTBEAT":
                        hb += 1
            pos = leader.global_position_int_encode(n * 20, 0, 0, 0, 0, 0, 0, 0, 0).pack(leader)
            if bundled:
                tx.sendto(pos + leader.heartbeat_encode(0, 0, 0, 0, 0).pack(leader), ("127.0.0.1", listen))
            else:
                tx.sendto(pos, ("127.0.0.1", listen))
                tx.sendto(other.heartbeat_encode(0, 0, 0, 0, 0).pack(other), ("127.0.0.1", listen))
        end = time.monotonic() + 0.5
        while time.monotonic() < end:
            try:
                for m in parser.parse_buffer(rx.recv(65536)) or []:
                    if m.get_type() == "GLOBAL_POSITION_INT":
                        got.append((m.time_boot_ms // 20, time.monotonic() - t0))
                    elif m.get_type() == "HEARTBEAT":
                        hb += 1
            except socket.timeout:
                pass
    finally:
        stop(proxy)
    sent = [n for n, _ in got]
    # decimation: one message every SEND_HZ / rate_hz = 10 sent
    kept = [n for n in range(0, int(SECONDS * SEND_HZ), 10)]
    chain = GilbertElliott(0.2, 2.0, [31, 1])
    predicted = [n for n in kept if not chain.lost()]
    assert sent == predicted  # exactly the messages the seeded model keeps
    assert 0.1 < 1 - len(predicted) / len(kept) < 0.35
    delays = [t - n / SEND_HZ for n, t in got]
    assert min(delays) >= 0.1 - 0.005 and sorted(delays)[len(delays) // 2] == pytest.approx(0.1, abs=0.015)
    assert hb >= 0.95 * SECONDS * SEND_HZ, "other traffic passes at once, unthinned"
