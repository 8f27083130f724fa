"""The lockstep swarm's floor: bare zenoh (and UDP) ping-pong with the swarm's payload sizes and
hops per tick, and nothing else (no physics, no control, no recording, no protobuf).

One process per role, as in the swarm:
- ``hub`` (the plant): per physics tick a ``sim/clock`` put; every ``--every`` ticks (a state
  tick) one state put per vessel, then waits for every vessel's answer on ``usv/*/cmd``;
- ``relay`` (the virtual leader): on its state, one UDP datagram of the leader's MAVLink frames
  to each follower, then its answer;
- ``follower``: on its state, waits for the leader's datagram of the previous tick (the
  watermark), then a status put and its answer.

    floor_pingpong.py hub --port P --vessels 3 --ticks 4000 [--every 2] [sizes]
    floor_pingpong.py relay --port P --id 1 --udp 15602,15603 [sizes]
    floor_pingpong.py follower --port P --id 2 --udp-in 15602 [sizes]

The hub prints ``ready`` when all answer, then ``pace X`` (sim seconds per wall second, the
state ticks at 50 Hz of sim time) at the end.
"""

from __future__ import annotations

import argparse
import json
import socket
import struct
import threading
import time

STATE_PERIOD_S = 0.02  # 50 Hz state ticks of sim time
HEAD = struct.Struct("<iI")  # every payload starts with (state tick, vessel id), padded to its size


def _payload(tick: int, vid: int, size: int) -> bytes:
    return HEAD.pack(tick, vid) + bytes(max(size - HEAD.size, 0))


def _session(listen: str | None, connect: str | None):
    import zenoh

    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps([listen or "tcp/127.0.0.1:0"]))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps([connect]))
    return zenoh.open(c)


def hub(a) -> None:
    s = _session(f"tcp/127.0.0.1:{a.port}", None)
    answered, cv, now = set(), threading.Condition(), [0]

    def on_cmd(sample):
        tick, vid = HEAD.unpack_from(sample.payload.to_bytes())
        with cv:
            if tick == now[0]:
                answered.add(vid)
                cv.notify()

    sub = s.declare_subscriber("usv/*/cmd", on_cmd)  # noqa: F841 - kept alive
    pubs = [s.declare_publisher(f"usv/{i}/state") for i in range(1, a.vessels + 1)]
    clock = s.declare_publisher("sim/clock")
    tick = bytes(a.clock_bytes)
    t_start = None
    for k in range(a.ticks):
        if k == a.ticks // 10:
            t_start = time.perf_counter()
        if k % a.every == 0:
            with cv:
                now[0] = k // a.every
                answered.clear()
            for _ in range(1 if k else 600):  # tick 0 again every 0.1 s until everyone has subscribed
                for i, p in enumerate(pubs):
                    p.put(_payload(k // a.every, i + 1, a.state_bytes))
                with cv:
                    if cv.wait_for(lambda: len(answered) >= a.vessels, 5.0 if k else 0.1):
                        break
            else:
                raise SystemExit("the relay and followers never answered")
            if len(answered) < a.vessels:
                raise SystemExit(f"tick {k}: {len(answered)} of {a.vessels} answers")
            if k == 0:
                print("ready", flush=True)
        clock.put(tick)
    el = time.perf_counter() - t_start
    state_ticks = (a.ticks - a.ticks // 10) / a.every
    print(f"pace {state_ticks * STATE_PERIOD_S / el:.2f}", flush=True)
    s.close()


def relay(a) -> None:
    s = _session(None, f"tcp/127.0.0.1:{a.port}")
    cmd = s.declare_publisher(f"usv/{a.id}/cmd")
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peers = [("127.0.0.1", int(p)) for p in a.udp.split(",") if p]

    def on_state(sample):
        tick, _ = HEAD.unpack_from(sample.payload.to_bytes())
        for p in peers:
            udp.sendto(_payload(tick, a.id, a.mavlink_bytes), p)
        cmd.put(_payload(tick, a.id, a.cmd_bytes))

    sub = s.declare_subscriber(f"usv/{a.id}/state", on_state)  # noqa: F841
    threading.Event().wait()


def follower(a) -> None:
    s = _session(None, f"tcp/127.0.0.1:{a.port}")
    cmd, status = s.declare_publisher(f"usv/{a.id}/cmd"), s.declare_publisher(f"usv/{a.id}/status")
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    udp.bind(("127.0.0.1", a.udp_in))
    heard, cv = [-1], threading.Condition()

    def rx():
        while True:
            tick, _ = HEAD.unpack_from(udp.recv(2048))
            with cv:
                heard[0] = max(heard[0], tick)
                cv.notify()

    def on_state(sample):
        tick, _ = HEAD.unpack_from(sample.payload.to_bytes())
        with cv:  # the leader's frames of the previous state tick (the lockstep watermark)
            cv.wait_for(lambda: heard[0] >= tick - 1, 2.0)
        status.put(_payload(tick, a.id, a.status_bytes))
        cmd.put(_payload(tick, a.id, a.cmd_bytes))

    threading.Thread(target=rx, daemon=True).start()
    sub = s.declare_subscriber(f"usv/{a.id}/state", on_state)  # noqa: F841
    threading.Event().wait()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("role", choices=("hub", "relay", "follower"))
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--id", type=int, default=1)
    ap.add_argument("--vessels", type=int, default=3)
    ap.add_argument("--ticks", type=int, default=4000)
    ap.add_argument("--every", type=int, default=2, help="physics ticks per state tick")
    ap.add_argument("--udp", default="", help="relay: the followers' UDP ports")
    ap.add_argument("--udp-in", type=int, default=0)
    for name, default in (("state", 80), ("cmd", 40), ("status", 150), ("clock", 20), ("mavlink", 100)):
        ap.add_argument(f"--{name}-bytes", type=int, default=default)
    a = ap.parse_args()
    {"hub": hub, "relay": relay, "follower": follower}[a.role](a)


if __name__ == "__main__":
    main()
