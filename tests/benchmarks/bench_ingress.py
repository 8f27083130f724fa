"""Benchmark: CPU a vessel's MAVLink link spends per hostile datagram (issue 13 item 3). Not a test.

A real ``MavlinkLink`` (autopilot/mavlink_link.py) listens on a loopback ``udpin`` port, as a
follower's leader port does; a sender process sends it the reliability suite's fuzzed frames
(tests/mavlink_fuzz.py: 60 % well-formed frames of every common message, 20 % bit-flipped, 10 %
truncated, 10 % noise), from several sources at a pace the reader keeps up with. Figure: process
CPU time (user + system, ``resource.getrusage``) per datagram received, three ways in the same run:

  screened       the vessel's link as it runs: the kernel filter (socket_filter.py), then the header
                 screen (frame_screen.py), in front of the parser
  python screen  the header screen alone (the filter detached): what a non-Linux host gets
  parsed         the same link with no screen (every datagram through pymavlink's parser): the baseline
  floor          a bare Python recvfrom loop on the same traffic

    .venv/bin/python tests/benchmarks/bench_ingress.py [--frames 20000] [--repeat 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import socket
import statistics
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))
os.environ.setdefault("MAVLINK20", "1")

from autopilot.frame_screen import ScreenRule  # noqa: E402
from autopilot.leader_input import LEADER_MSG_IDS  # noqa: E402
from autopilot.mavlink_link import MavlinkLink  # noqa: E402
from autopilot.socket_filter import detach  # noqa: E402
from autopilot.mavlink_vehicle import VEHICLE_MSG_IDS  # noqa: E402
from autopilot.udp_guard import UdpinPolicy  # noqa: E402

SENDER = r"""
import socket, sys, time
sys.path.insert(0, sys.argv[3])
from mavlink_fuzz import frames
port, n = int(sys.argv[1]), int(sys.argv[2])
pool = frames(seed=7, count=4000, src_sysids=(255, 1, 3, 200), target_sysids=(0, 2, 3, 255))
socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(4)]
print("go", flush=True); sys.stdin.readline()
t0 = time.monotonic()
for i in range(n):
    socks[i % 4].sendto(pool[i % len(pool)], ("127.0.0.1", port))
    ahead = (i + 1) / float(sys.argv[4]) - (time.monotonic() - t0)
    if ahead > 0.001:
        time.sleep(ahead)
"""


def _cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


FOLLOWER = ScreenRule(2, VEHICLE_MSG_IDS, LEADER_MSG_IDS, 1)  # what follower 2 of vessel 1 reads (process.py)


def _receive(kind: str, frames: int, rate_hz: float) -> tuple[float, Counter]:
    """(CPU s per datagram sent, the link's counters) for one way of reading."""
    port = _free_port()
    counters: Counter = Counter()
    policy = UdpinPolicy(rate_hz=1e9, burst=1e9)  # this measures parsing, not the rate limit
    got = [0]
    if kind == "floor":
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind(("127.0.0.1", port))
        sock.settimeout(0.5)
        link = None
    else:
        rule = FOLLOWER if kind != "parsed" else None
        link = MavlinkLink(2, [f"udpin:127.0.0.1:{port}"], counters, udpin_policy=policy, screen_rule=rule)
        if kind == "python screen":
            for c in link.conns:
                detach(c.port)
        link.start(lambda msg: got.__setitem__(0, got[0] + 1))
    sender = subprocess.Popen([sys.executable, "-c", SENDER, str(port), str(frames), str(ROOT / "tests"), str(rate_hz)],
                              stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    sender.stdout.readline()
    c0 = _cpu_s()
    sender.stdin.write("\n")
    sender.stdin.flush()
    if link is None:
        while True:
            try:
                sock.recvfrom(65535)
            except TimeoutError:  # the sender is done (the wait is idle, not CPU)
                break
        sock.close()
    else:
        sender.wait()
        time.sleep(0.5)  # the reader drains what is left
    c1 = _cpu_s()
    if link is not None:
        link.close()
    sender.wait()
    counters["delivered"] = got[0]
    return (c1 - c0) / max(frames, 1), counters


KINDS = ("screened", "python screen", "parsed", "floor")


def measure(frames: int, rate_hz: float, repeat: int) -> dict[str, dict]:
    """Per way of reading: CPU µs per datagram of each repeat, and the link's counters of the last."""
    out = {}
    for kind in KINDS:
        runs = [_receive(kind, frames, rate_hz) for _ in range(repeat)]
        samples = [cpu * 1e6 for cpu, _ in runs]
        out[kind] = {"us_per_datagram_median": statistics.median(samples), "samples": samples,
                     "counters": dict(runs[-1][1])}
        print(f"{kind}: {statistics.median(samples):.1f} us CPU per datagram ({', '.join(f'{s:.1f}' for s in samples)}); "
              f"counters {dict(runs[-1][1])}", file=sys.stderr, flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=20000)
    ap.add_argument("--rate", type=float, default=5000.0, help="datagrams/s the sender keeps (default 5000)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", default=None)
    a = ap.parse_args(argv)
    out = measure(a.frames, a.rate, a.repeat)
    print("| reading | CPU µs per hostile datagram (median) | ratio to parsed |")
    print("|---|---|---|")
    for kind, r in out.items():
        print(f"| {kind} | {r['us_per_datagram_median']:.1f} | {r['us_per_datagram_median'] / out['parsed']['us_per_datagram_median']:.2f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
