"""``usv-link-proxy``: the leader's MAVLink link to one follower, impaired on the wire.

Sits between the leader's ``udpout`` and the follower's ``udpin``: every datagram that arrives on
``--listen`` is parsed; the leader's GLOBAL_POSITION_INT (and the ATTITUDE sent with it) is
decimated to ``rate_hz``, dropped by the Gilbert–Elliott chain of physics/radio.py (seeded: the
same losses as the simulator's leader link for the same seed and follower index) and delivered
``latency_ms`` late; everything else passes at once (a bundle of frames is split: its position
frames go their way, the rest at once). Replies from the follower are dropped (the
leader does not listen). Real time only: a lockstep swarm's timing is the plant's, not the
wall clock's, so ``usv-swarm --leader-link`` refuses ``--lockstep``.

    python -m sitl_plant.process.link_proxy --listen 127.0.0.1:14700 --to 127.0.0.1:14602 --leader 1 \
        --spec loss=0.1,latency_ms=100,rate_hz=5,burst=2,seed=12 --index 0
"""

from __future__ import annotations

import heapq
import signal
import socket
import sys
import threading
import time
from collections import Counter

from pymavlink.dialects.v20 import ardupilotmega as mav

from autopilot.console_script import Parser
from sitl_plant.impairments import ImpairmentError, LeaderLinkImpairment
from sitl_plant.physics.radio import GilbertElliott

SPEC_KEYS = {"loss": float, "latency_ms": float, "rate_hz": float, "burst": float, "seed": int}
POSITION = ("GLOBAL_POSITION_INT", "ATTITUDE")


def parse_link_spec(text: str) -> LeaderLinkImpairment:
    """'loss=0.1,latency_ms=100,rate_hz=5[,burst=2][,seed=12]' -> the impairment (validated)."""
    vals = {"loss": 0.0, "latency_ms": 0.0, "rate_hz": 10.0, "burst": 1.0, "seed": 12}
    for part in filter(None, (p.strip() for p in text.split(","))):
        key, _, raw = part.partition("=")
        if key not in SPEC_KEYS or not raw:
            raise ImpairmentError(f"--leader-link: {part!r}: expected one of {', '.join(f'{k}=' for k in SPEC_KEYS)}")
        try:
            vals[key] = SPEC_KEYS[key](raw)
        except ValueError:
            raise ImpairmentError(f"--leader-link: {key}: {raw!r} is not a number") from None
    if not (0.0 <= vals["loss"] < 1.0 and vals["burst"] >= 1.0 and 0.1 <= vals["rate_hz"] <= 100.0
            and 0.0 <= vals["latency_ms"] <= 5000.0):
        raise ImpairmentError("--leader-link: need 0 <= loss < 1, burst >= 1, 0.1 <= rate_hz <= 100, 0 <= latency_ms <= 5000")
    return LeaderLinkImpairment(True, vals["seed"], vals["rate_hz"], vals["latency_ms"] * 1e-3, vals["loss"], vals["burst"])


class LinkProxy:
    def __init__(self, listen: tuple[str, int], to: tuple[str, int], leader_sysid: int, cfg: LeaderLinkImpairment,
                 index: int) -> None:
        self.cfg = cfg
        self.to = to
        self.leader = leader_sysid
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(listen)
        self.sock.settimeout(0.01)
        self.out = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.chain = GilbertElliott(cfg.loss, cfg.burst_len, [cfg.seed, index])
        self.parser = mav.MAVLink(None)
        self.parser.robust_parsing = True
        self.counts: Counter = Counter()
        self._queue: list[tuple[float, int, bytes]] = []
        self._n = 0
        self._next_send = 0.0
        self._passing = False  # the current position message was kept: its ATTITUDE passes too
        self.stop = threading.Event()

    def _decide(self, msg) -> bool:
        """Keep this leader position message? Decimation to rate_hz on the leader's own clock
        (time_boot_ms, so the choice does not depend on network jitter), then the loss chain."""
        if msg.get_type() == "ATTITUDE":
            return self._passing
        t = msg.time_boot_ms * 1e-3
        if t + 1e-4 < self._next_send:
            self.counts["decimated"] += 1
            self._passing = False
            return False
        while self._next_send <= t + 1e-4:
            self._next_send += 1.0 / self.cfg.rate_hz
        self._passing = not self.chain.lost()
        self.counts["sent" if self._passing else "lost"] += 1
        return self._passing

    def handle(self, data: bytes, now: float) -> None:
        """A datagram with none of the leader's position frames passes at once, untouched; from
        one that has them (the leader bundles a tick's frames: mavlink_link.py ``hold``) the
        position frames kept go ``latency_ms`` late and the others at once, as two datagrams."""
        position, rest = [], []
        for m in self.parser.parse_buffer(data) or []:
            (position if m.get_srcSystem() == self.leader and m.get_type() in POSITION else rest).append(m)
        if not position:
            self._push(now, data)
            return
        kept = [m for m in position if self._decide(m)]
        for due, msgs in ((now, rest), (now + self.cfg.latency_s, kept)):
            if msgs:
                self._push(due, b"".join(bytes(m.get_msgbuf()) for m in msgs))

    def _push(self, due: float, data: bytes) -> None:
        self._n += 1
        heapq.heappush(self._queue, (due, self._n, data))

    def run(self) -> None:
        while not self.stop.is_set():
            try:
                data, _ = self.sock.recvfrom(65536)
                self.handle(data, time.monotonic())
            except socket.timeout:
                pass
            now = time.monotonic()
            while self._queue and self._queue[0][0] <= now:
                _, _, data = heapq.heappop(self._queue)
                self.out.sendto(data, self.to)


def _addr(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    return host or "127.0.0.1", int(port)


def main(argv: list[str] | None = None) -> int:
    ap = Parser(prog="usv-link-proxy", description=__doc__.split("\n\n")[0])
    ap.add_argument("--listen", required=True, help="HOST:PORT the leader sends to")
    ap.add_argument("--to", required=True, help="HOST:PORT of the follower's udpin")
    ap.add_argument("--leader", type=int, required=True, help="the leader's MAVLink sysid")
    ap.add_argument("--spec", required=True, help="loss=,latency_ms=,rate_hz=[,burst=][,seed=]")
    ap.add_argument("--index", type=int, default=0, help="follower index (the loss chain's seed stream)")
    args = ap.parse_args(argv)
    try:
        proxy = LinkProxy(_addr(args.listen), _addr(args.to), args.leader, parse_link_spec(args.spec), args.index)
    except (ImpairmentError, OSError, ValueError) as exc:
        print(f"usv-link-proxy: error: {exc}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: proxy.stop.set())
    signal.signal(signal.SIGINT, lambda *_: proxy.stop.set())
    print("ready", flush=True)
    proxy.run()
    print(f"usv-link-proxy: {dict(proxy.counts)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
