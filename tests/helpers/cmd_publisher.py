"""Scripted command publisher for plant tests: a stand-in autopilot.

    python cmd_publisher.py --connect tcp/127.0.0.1:PORT --id 2 --tau-u 5e4 --tau-r 1e6 [--lockstep]

Declares the liveliness token usv/<id>/alive/autopilot and publishes a constant ActuatorCommand
on usv/<id>/cmd: in --lockstep mode one per received usv/<id>/state (answering its tick),
otherwise at --rate-hz. Prints "ready" once declared. Stops on SIGINT/SIGTERM.
"""

import argparse
import signal
import sys
import threading

from autopilot.msgs import SCHEMA_VERSION, ActuatorCommand, CommandMode, VesselState
from autopilot.zenoh_link import open_session


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--connect", required=True)
    ap.add_argument("--id", type=int, required=True)
    ap.add_argument("--tau-u", type=float, default=0.0)
    ap.add_argument("--tau-r", type=float, default=0.0)
    ap.add_argument("--lockstep", action="store_true")
    ap.add_argument("--rate-hz", type=float, default=50.0)
    a = ap.parse_args()
    s = open_session(["tcp/127.0.0.1:0"], [a.connect])
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    from autopilot.zenoh_link import payload_encoding

    pub = s.declare_publisher(f"usv/{a.id}/cmd", encoding=payload_encoding("ActuatorCommand"))
    seq = [0]

    def send(tick: int, stamp_ns: int) -> None:
        seq[0] += 1
        pub.put(ActuatorCommand(schema_version=SCHEMA_VERSION, vessel_id=a.id, stamp_ns=stamp_ns, seq=seq[0],
                                state_tick=tick, tau_u_n=a.tau_u, tau_r_nm=a.tau_r,
                                mode=CommandMode.COMMAND_MODE_FORMATION).SerializeToString())

    if a.lockstep:
        def on_state(sample):
            st = VesselState.FromString(sample.payload.to_bytes())
            send(st.tick, st.stamp_ns)
        sub = s.declare_subscriber(f"usv/{a.id}/state", on_state)  # noqa: F841
    token = s.liveliness().declare_token(f"usv/{a.id}/alive/autopilot")  # noqa: F841
    print("ready", flush=True)
    while not stop.is_set():
        if not a.lockstep:
            send(0, 0)
        stop.wait(1.0 / a.rate_hz)
    s.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
