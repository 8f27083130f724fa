"""``usv-plant``: the SITL plant process — the sea and the hulls, over zenoh.

    usv-plant --scenario NAME|FILE [--preset P] [--set k=v ...] [--zenoh tcp/127.0.0.1:7447]
              [--connect ENDPOINT ...] [--zenoh-mode peer|router] [--pacing realtime|lockstep] [--speedup X]
              [--duration S] [--mcap FILE] [--wait-autopilots N] [--wait-relays] [--wait-timeout S]

Every payload travels in the typed envelope application/protobuf;usv.v1.<Message> (zenoh encoding,
autopilot/zenoh_link.py payload_encoding); a sample of another type is rejected as wrong_type.
Reads (zenoh):
  usv/<id>/cmd                 ActuatorCommand, per dynamic vessel (validated, held, timed out)
  usv/*/alive/autopilot        liveliness of the autopilots (lockstep waits for these)
  usv/*/alive/virtual-leader   liveliness of the relays of kinematic vessels (lockstep waits for them too)
Writes (zenoh):
  usv/<id>/state               VesselState at plant.state_rate_hz (leader: kinematic)
  sim/clock                    SimClock every physics tick
  usv/<id>/alive/plant         liveliness token per simulated vessel
  usv/<id>/plant/stopped       empty, once, just before the tokens go at a clean stop (end of
                               --duration, SIGINT): the autopilots tell a finished run from a dead plant
Records (MCAP, every physics tick):
  usv/<id>/state, usv/<id>/cmd_applied, usv/<id>/loads, plant/tick
and the viewer channels of the truth in Foxglove's schemas (autopilot/viz.py; sim-time timestamps,
wall-clock log_time), every vessel at 10 Hz of sim time: plant/usv/<id>/fix (LocationFix),
plant/usv/<id>/tf (map -> usv_<id>_truth), plant/usv/<id>/scene (the hull); plant/log (foxglove.Log)
for each zeroed stale command and lockstep timeout

Pacing: realtime (deadline t0 + k h / speedup, overruns counted, no catch-up burst) or lockstep
(after each state publication, wait until every live autopilot and every live relay of a kinematic
vessel has answered that state's tick, or lockstep_timeout; then the tick proceeds with the held
commands: never a deadlock). Waiting for the relays too makes a lockstep swarm deterministic: the
leader telemetry a relay sends for tick k has left before any follower sees tick k + 1.
Across hosts (README, "Beyond one machine"): --zenoh tcp/0.0.0.0:7447 --zenoh-mode router makes
the plant's own session zenoh's router (in process), and each boat's autopilot connects to
tcp/<plant-host>:7447.
SIGINT/SIGTERM: the MCAP is closed with its index, zenoh closed, exit 0.
Exit codes: 0 clean stop, 2 bad arguments or scenario, or a busy zenoh port (one line, no traceback).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
import threading
import time
from collections import Counter, deque

from autopilot.console_script import Parser, add_version_flag, non_negative_int, positive_float, run
from autopilot.msgs import SCHEMA_VERSION, Pacing, PlantTick, SimClock
from autopilot.rt_sched import raise_loop_priority, settle_heap
from autopilot.viz import MAV_SEVERITY_WARNING, VesselViz, fill_log
from autopilot.zenoh_link import close_session, open_session, payload_encoding, undeclare_all
from foxglove_schemas_protobuf.Log_pb2 import Log

from .core import PlantCore, PlantSettings
from .participants import Participants, vessel_id_of
from .state_outbox import StateOutbox
from sitl_plant.scenario import ScenarioError, resolve

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
log = logging.getLogger("usv-plant")


class PlantProcess:
    def __init__(self, args, scn) -> None:
        self.args = args
        self.core = PlantCore(scn, PlantSettings.from_scenario(scn))
        self.pacing = Pacing.PACING_LOCKSTEP if args.pacing == "lockstep" else Pacing.PACING_REALTIME
        self.stop = threading.Event()
        self.inbox: deque[tuple[str, bytes]] = deque()
        self.wake = threading.Event()
        self.session = open_session([args.zenoh], args.connect, args.zenoh_namespace, args.zenoh_mode)
        self.tokens = [self.session.liveliness().declare_token(f"usv/{vid}/alive/plant")
                       for vid in self.core.kinematic_ids + self.core.ids]
        self.outbox = StateOutbox({vid: self.session.declare_publisher(f"usv/{vid}/state",
                                                                       encoding=payload_encoding("VesselState"))
                                   for vid in self.core.kinematic_ids + self.core.ids},  # lockstep: all at once
                                  None if self.pacing == Pacing.PACING_LOCKSTEP else self.core.h_s / args.speedup)
        self.clock_pub = self.session.declare_publisher("sim/clock", encoding=payload_encoding("SimClock"))
        self._cmd_encoding = payload_encoding("ActuatorCommand")
        self.cmd_sub = self.session.declare_subscriber("usv/*/cmd", self._on_cmd)
        self.participants = Participants(self.session, self.core.ids, self.core.kinematic_ids, self.wake)
        from autopilot.recorder import McapRecorder

        self.rec = McapRecorder(args.mcap) if args.mcap else None
        self.viewer = PlantViewer(self.rec, self.core.kinematic_ids + self.core.ids)
        if self.rec:
            self.rec.add_metadata("scenario", {"name": scn.name, "pacing": args.pacing, "speedup": args.speedup,
                                              "physics_step_s": scn.physics_step_s})
        self.lockstep_timeouts = 0
        self.overruns = 0
        self.clock_msg, self.tick_msg = SimClock(schema_version=SCHEMA_VERSION, physics_step_ns=self.core.h_ns,
                                                 pacing=self.pacing, speedup=args.speedup), PlantTick()  # reused
        self.topics = _topics(self.core.kinematic_ids + self.core.ids)

    # zenoh callbacks (zenoh threads): only enqueue
    def _on_cmd(self, sample) -> None:  # another type on the key: rejected as wrong_type, not decoded
        typed = sample.encoding == self._cmd_encoding
        self.inbox.append((str(sample.key_expr), sample.payload.to_bytes() if typed else None))
        self.wake.set()

    def _drain(self) -> None:
        core = self.core
        while self.inbox:
            key, payload = self.inbox.popleft()
            reason = core.submit(vessel_id_of(key), payload)
            if reason is not None:
                n = core.rejected[reason]
                if n == 1 or n % 100 == 0:
                    log.warning("dropped command on %s: %s (%d so far for this reason)", key, reason, n)

    def wait_for_autopilots(self, n: int, timeout_s: float, relays: bool = False) -> bool:
        """Before tick 0: until n autopilots (and, with ``relays``, a relay of every kinematic
        vessel) are alive; False after timeout_s."""
        end = time.monotonic() + timeout_s
        p = self.participants
        while (len(p.live_autopilots()) < n or (relays and p.missing_relays())) and not self.stop.is_set():
            if time.monotonic() > end:
                return False
            time.sleep(0.01)
        return True

    def _lockstep_wait(self, tick: int) -> int:
        t0 = time.monotonic_ns()
        end = time.monotonic() + self.core.settings.lockstep_timeout_s
        while not self.stop.is_set():
            self._drain()
            pending = [vid for vid in self.participants.lockstep_members() if not self.core.answered(vid, tick)]
            if not pending:
                break
            if time.monotonic() > end:
                self.lockstep_timeouts += 1
                self.viewer.note(self.core.t_ns, f"lockstep tick {tick}: no answer from {pending}; held commands used")
                break
            self.wake.wait(0.002)
            self.wake.clear()
        return time.monotonic_ns() - t0

    def run(self) -> int:
        core, args = self.core, self.args
        last_tick = int(round(args.duration / core.h_s)) if args.duration else None
        log.info("plant %s: %d dynamic + %d kinematic vessels, physics %.0f Hz, state %.0f Hz, %s",
                 core.scn.name, len(core.ids), len(core.kinematic_ids), 1 / core.h_s,
                 core.settings.state_rate_hz, args.pacing)
        self._t0 = time.monotonic()
        while not self.stop.is_set() and (last_tick is None or core.tick <= last_tick):
            lateness_ns = self._pace(core.tick) if self.pacing == Pacing.PACING_REALTIME else 0
            self._tick(lateness_ns)
        return 0

    def _pace(self, k: int) -> int:
        """Real time: sleep until tick k's deadline t0 + k h / speedup; returns the lateness (ns).
        An overrun moves the time origin instead of bursting catch-up ticks."""
        period_wall_s = self.core.h_s / self.args.speedup
        deadline = self._t0 + k * period_wall_s
        self.outbox.put_until(deadline)  # the last state tick's states still waiting (state_outbox.py)
        now = time.monotonic()
        if now < deadline:
            self.stop.wait(deadline - now)
            return 0
        if now - deadline > period_wall_s:
            self.overruns += 1
            self._t0 += (now - deadline)
        return int((now - deadline) * 1e9)

    def _tick(self, lateness_ns: int) -> None:
        """One physics tick: commands in, states out (and the lockstep wait), clock, record, step."""
        core = self.core
        k = core.tick
        start = time.monotonic_ns()
        wall = time.time_ns()
        self._drain()
        waited = 0
        states = None
        if core.is_state_tick():
            states = core.state_messages()
            measured = core.measured_messages(states)  # the truth unless [impairments.own_state] is on
            self.outbox.publish(measured, start * 1e-9)
            if self.rec and measured is not states:
                _record_measured(self.rec, self.topics, measured, core.t_ns, wall)
            if self.pacing == Pacing.PACING_LOCKSTEP:
                waited = self._lockstep_wait(k)
        for vid in core.apply_timeouts():
            self.viewer.note(core.t_ns, f"vessel {vid}: command older than {core.settings.cmd_timeout_s:.2f} s, thrust and torque zeroed")
        self.clock_msg.stamp_ns, self.clock_msg.tick = core.t_ns, k  # its other fields never change
        self.clock_pub.put(self.clock_msg.SerializeToString())
        if self.rec:
            self._record(states, wall)
        t_sim = core.t_ns
        core.step()
        if self.rec:
            self.rec.write("plant/tick", _tick_message(self.tick_msg, core, t_sim, k, wall, lateness_ns, time.monotonic_ns()
                                                       - start - waited, waited, self.lockstep_timeouts), t_sim, wall)

    def _record(self, states, wall) -> None:
        """The physics tick's records, in one ``write_many``: every vessel's state, applied (and
        held) command and loads, and the viewer's channels when they are due."""
        core, topics = self.core, self.topics
        t = core.t_ns
        states = states if states is not None else core.state_messages(publish=False)
        held = core.held_messages() if core.scn.impairments.thrusters.enabled else []
        self.rec.write_many([(topics[m.vessel_id][topic], m, None) for topic, msgs in (
            ("state", states), ("cmd_applied", core.applied_messages()), ("cmd_held", held),
            ("loads", core.load_messages())) for m in msgs] + self.viewer.records(states, t), t, wall)

    def close(self) -> None:
        core = self.core
        if self.rec:
            self.rec.add_metadata("counters", {
                "ticks": core.tick, "stale_events": core.stale_events, "lockstep_timeouts": self.lockstep_timeouts,
                "overruns": self.overruns, "new_epochs": core.new_epochs, "states_late": self.outbox.late,
                **{f"rejected_{k}": v for k, v in core.rejected.items()}})
            self.rec.close()
        self.outbox.put_until(float("inf"))  # the last state tick's states, before the stop is said
        self.participants.close()
        _say_stopped(self.session, self.core.kinematic_ids + self.core.ids)
        undeclare_all([self.cmd_sub, *self.tokens])
        close_session(self.session)
        log.info("stopped at tick %d (t = %.2f s): stale events %d, lockstep timeouts %d, overruns %d, "
                 "new command epochs %d, rejected %s", core.tick, core.t_s, core.stale_events, self.lockstep_timeouts,
                 self.overruns, core.new_epochs, dict(core.rejected) or "none")


STOPPED_LEAD_S = 0.1  # wall: the stopped notices' head start over the tokens' removal


def _say_stopped(session, vessel_ids) -> None:
    """A clean stop, not a death: usv/<id>/plant/stopped before the tokens go (autopilot readiness.py).
    Never dropped (congestion control BLOCK: a put may otherwise be dropped when the queue is full
    at shutdown), and given STOPPED_LEAD_S before the tokens go: a put and a liveliness change
    travel separately, and an autopilot that saw the token go first told its GCS "plant lost"
    (CRITICAL) at the end of every such run."""
    import zenoh

    for vid in vessel_ids:
        try:
            session.put(f"usv/{vid}/plant/stopped", b"", congestion_control=zenoh.CongestionControl.BLOCK, express=True)
        except Exception:  # noqa: BLE001 - shutting down anyway
            pass
    time.sleep(STOPPED_LEAD_S)


class PlantViewer:
    """The plant's viewer channels (autopilot/viz.py) in its MCAP (``rec``; None: none): the
    truth of every vessel at viz.VIZ_RATE_HZ of sim time, and its warnings as plant/log."""

    def __init__(self, rec, vessel_ids: list[int]) -> None:
        self.rec = rec
        self.viz = {vid: VesselViz(vid, truth=True) for vid in vessel_ids}
        self.log_msg = Log(name="plant")

    def records(self, states, t_ns: int) -> list[tuple[str, object, None]]:
        """(topic, message, None) of the fix, transform and scene of each vessel of ``states``
        whose viewer channels are due (each vessel's are its own messages, valid until its next)."""
        out = []
        for m in states:
            viz = self.viz[m.vessel_id]
            if viz.due(t_ns):
                fix, tf = viz.pose(t_ns, m.lat_deg, m.lon_deg, m.x_n_m, m.y_e_m, m.psi_rad, m.u_ms, m.v_ms)
                out += ((viz.topics["fix"], fix, None), (viz.topics["tf"], tf, None),
                        (viz.topics["scene"], viz.setpoint(t_ns, None), None))
        return out

    def note(self, t_ns: int, text: str) -> None:
        """A warning to the process log and, as foxglove.Log, to the MCAP."""
        log.warning("%s", text)
        if self.rec:
            self.rec.write("plant/log", fill_log(self.log_msg, t_ns, MAV_SEVERITY_WARNING, text), t_ns)


def _topics(ids: list[int]) -> dict[int, dict[str, str]]:
    """Each vessel's MCAP topic names, formatted once (not per record)."""
    return {vid: {k: f"usv/{vid}/{k}" for k in ("state", "cmd_applied", "cmd_held", "loads", "state_measured")}
            for vid in ids}


def _record_measured(rec, topics, measured, t_ns: int, wall: int) -> None:
    """The followers' states as sent to the autopilots (with [impairments.own_state])."""
    rec.write_many([(topics[m.vessel_id]["state_measured"], m, None) for m in measured if not m.kinematic], t_ns, wall)


def _tick_message(m: PlantTick, core, t_sim: int, k: int, wall: int, lateness_ns: int, compute_ns: int,
                  waited_ns: int, lockstep_timeouts: int) -> PlantTick:
    """The tick's timing record, every field of the one reused message set."""
    n_stale = sum(core.stale)
    m.schema_version, m.stamp_ns, m.tick, m.wall_ns, m.lateness_ns = SCHEMA_VERSION, t_sim, k, wall, lateness_ns
    m.compute_ns, m.waited_ns, m.commands_fresh, m.commands_stale = compute_ns, waited_ns, len(core.ids) - n_stale, n_stale
    m.lockstep_timeouts, m.rejected_total = lockstep_timeouts, sum(core.rejected.values())
    return m


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="usv-plant", description=__doc__.split("\n\n")[0])
    add_version_flag(ap)
    ap.add_argument("--scenario", required=True, help="built-in name or TOML file")
    ap.add_argument("--preset", default=None, help="preset table of the scenario (default: practical, when present)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--zenoh", default=DEFAULT_ENDPOINT, help=f"endpoint to listen on (default {DEFAULT_ENDPOINT})")
    ap.add_argument("--connect", action="append", default=[], help="zenoh endpoint to connect to (repeatable)")
    ap.add_argument("--zenoh-mode", choices=("peer", "router"), default="peer",
                    help="peer (one host) or router: the plant host's session routes for the boats of a swarm "
                         "across hosts (listen on a reachable address, e.g. --zenoh tcp/0.0.0.0:7447)")
    ap.add_argument("--zenoh-namespace", default=None, metavar="NS",
                    help="zenoh namespace: a prefix on every key (usv-swarm -I N: usv-i<N>)")
    ap.add_argument("--pacing", choices=("realtime", "lockstep"), default="realtime")
    ap.add_argument("--speedup", type=positive_float, default=1.0, help="realtime: sim seconds per wall second")
    ap.add_argument("--duration", type=positive_float, default=None, help="sim seconds to run (default: until SIGINT)")
    ap.add_argument("--mcap", default=None, help="record every physics tick to this MCAP file")
    ap.add_argument("--wait-autopilots", type=non_negative_int, default=0,
                    help="before tick 0, wait for N live autopilots")
    ap.add_argument("--wait-relays", action="store_true",
                    help="before tick 0, also wait for a live relay of every kinematic vessel (the swarm starts "
                         "every process at once)")
    ap.add_argument("--wait-timeout", type=positive_float, default=30.0)
    ap.add_argument("--rt-priority", type=int, choices=range(0, 100), default=0, metavar="N",
                    help="realtime: the physics loop thread at SCHED_RR priority N (autopilot/rt_sched.py; 0: off)")
    ap.add_argument("--log-level", default="INFO", type=str.upper,
                    choices=("DEBUG", "INFO", "WARNING", "ERROR", "CRITICAL"))
    return ap


def main(argv: list[str] | None = None) -> int:
    return run("usv-plant", _main, argv)


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=args.log_level, stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        from sitl_plant.scenario import load_document

        preset = args.preset
        if preset is None and "practical" in load_document(args.scenario).get("presets", {}):
            preset = "practical"  # the plant serves the autopilots, which run the practical preset
        scn = resolve(args.scenario, preset, args.set)
        proc = PlantProcess(args, scn)
    except (ScenarioError, ValueError) as exc:
        print(f"usv-plant: error: {exc}", file=sys.stderr)
        return 2

    def on_signal(signum, frame):
        proc.stop.set()
        proc.wake.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        waiting = args.wait_autopilots or args.wait_relays
        if waiting and not proc.wait_for_autopilots(args.wait_autopilots, args.wait_timeout, args.wait_relays):
            log.error("only %d of %d autopilots alive after %.0f s (relays missing: %s)",
                      len(proc.participants.live_autopilots()), args.wait_autopilots, args.wait_timeout,
                      proc.participants.missing_relays() if args.wait_relays else "not waited for")
        raise_loop_priority(args.rt_priority, Counter())  # this (the physics) thread only; refused: one warning
        settle_heap()  # no full garbage collection of the start-up heap in the physics loop
        print("ready", flush=True)
        return proc.run()
    finally:
        proc.close()


if __name__ == "__main__":
    sys.exit(main())
