"""``usv-swarm`` (behind ``deploy/sitl/swarm.sh``): launch a whole SITL formation.

    usv-swarm [--scenario paper-line|paper-circle|FILE] [-n/--count N] [-I N] [--lockstep]
              [--speedup X] [--duration S] [--log-dir DIR] [--out udp:HOST:PORT ...]
              [-L lat,lon[,alt,heading]] [-w/--wipe] [--state-dir DIR]
              [--gcs-port 14550] [--zenoh-port 7447] [--peer-base-port 15600] [--leader-link SPEC]
              [--foxglove [PORT]] [--tcp-port 5760] [--signing-key FILE] [--rt-priority N]
              [--host-many K]

Starts, each with its own config file and log in the run's log directory:
  the plant (usv-plant, scenario written to DIR/scenario.toml with N followers),
  the leader (usv-autopilot, role virtual-leader, relaying the plant's kinematic leader),
  N followers (usv-autopilot, role follower, sysids leader+1 ...),
waits until each says "ready", prints how to connect a ground station, and runs until Ctrl-C,
SIGTERM or the end of --duration. Then it stops every process it started (by PID, autopilots
first, then the plant), waits for their logs to close, and prints a summary per follower from
the MCAP logs (also DIR/metrics.json). A process that dies early is reported with the tail of
its output and the exit code is 1.

Instances (-I N): every port moves, 10 per instance as in ArduPilot (layout in
gcs_tools/swarm_instance.py), and a busy port stops the swarm before anything starts. --out adds
MAVLink outputs to every vessel. Parameters persist per instance between runs (ArduPilot's
eeprom): in instance-<I>/ next to the run folder (logs/instance-0/); -w/--wipe resets them.
-L/--home moves the local frame's origin (and, with a heading, turns the scene to it).
Each vessel (sysid 1 ... 10) also serves MAVLink on TCP, one client at a time, as ArduPilot SITL:
5760 + 10 I + sysid - 1 (--tcp-port is instance 0's first). --foxglove [PORT] serves every
vessel's viewer channels live over the Foxglove WebSocket protocol on 127.0.0.1:PORT + 10 I
(default 8765; gcs_tools/foxglove_live.py, the foxglove extra). --signing-key FILE signs the
formation's MAVLink with one key: each vessel signs what it sends and refuses unsigned commands,
parameter sets, mode changes and leader telemetry (a ground station needs the key to command).
--rt-priority N runs every vessel's loop thread, and the plant's, at SCHED_RR priority N (rt_sched.py):
on a box shared by many vessels its lateness then stays well under a millisecond under load.
--host-many K runs K followers per autopilot process (autopilot/host_many.py), each still its own
vehicle, zenoh participant and MCAP, sharing one interpreter (a sixth of the memory a vessel); in
real time one thread runs their ticks in deadline order, staggered over the period
(autopilot/tick_scheduler.py; --host-loop threads: a loop thread each instead).

N other than the scenario's own follower count generates a V: follower i at 6 (i // 2 + 1) m,
+-135 deg from the leader's heading (starboard for even i), starting 3 m behind its slot.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import signal
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from autopilot.console_script import (Parser, UserMistake, add_version_flag, non_negative_int, positive_float,
                                      positive_int, run)
from autopilot.mavlink_link import load_signing_key
from gcs_tools.swarm_instance import (FOXGLOVE_PORT, TCP_PORT, Home, InstancePorts, extra_outputs, live_view_port,
                                      parameter_dir)
from gcs_tools.swarm_onboard import controller_params, leader_link_params, proxy_argv, proxy_port

BIN = Path(sys.executable).parent


def _cmd(name: str) -> str:
    p = BIN / name
    return str(p) if p.exists() else name


def formation_doc(scenario: str, n: int | None) -> dict:
    from autopilot.control.geometry import Geometry, VesselState, slot_position
    from sitl_plant.scenario import build, load_document

    doc = load_document(scenario)
    presets = doc.pop("presets", {})
    if "practical" in presets:  # the plant serves autopilots that fly the practical preset
        def merge(a, b):
            for k, v in b.items():
                if isinstance(v, dict) and isinstance(a.get(k), dict):
                    merge(a[k], v)
                else:
                    a[k] = v
        merge(doc, presets["practical"])
    base = build(copy.deepcopy(doc))
    if n is None or n == len(base.followers):
        return doc
    if n < 1:
        raise ValueError("-n must be >= 1")
    lead = VesselState(*base.leader_path.state(0.0))
    template = doc["followers"][0]
    fl = []
    for i in range(n):
        k, side = i // 2 + 1, (1 if i % 2 == 0 else -1)
        geom = Geometry(6.0 * k, side * math.radians(135.0))
        sx, sy = slot_position(lead, geom)
        fl.append(dict(template, id=base.leader_id + 1 + i, x_m=sx - 3.0 * math.cos(lead.psi_rad),
                       y_m=sy - 3.0 * math.sin(lead.psi_rad), psi_rad=lead.psi_rad, u_ms=0.0, v_ms=0.0, r_rads=0.0,
                       dist_m=geom.dist_m, angle_rad=geom.angle_rad))
    doc["followers"] = fl
    return doc


def vessel_toml(sysid: int, role: str, endpoints: list[str], zenoh_port: int, pacing: str, log_dir: Path,
                origin: tuple[float, float], params: dict, time_scale: float = 1.0, param_dir: Path | None = None,
                namespace: str | None = None, signing_key: Path | None = None, rt_priority: int = 0) -> str:
    eps = ", ".join(json.dumps(e) for e in endpoints)
    # SITL: arm at the first tick the pre-arm checks pass; the plant's state is RTK-grade truth; the
    # hulls run on the simulated battery (a virtual leader has none)
    prm = "\n".join(f"{k} = {v!r}" for k, v in {**({} if role == "virtual-leader" else {"BATT_MONITOR": 4}),
                                                  **params}.items())
    return (f"# written by usv-swarm\n[vehicle]\nsysid = {sysid}\nrole = \"{role}\"\narm_on_start = true\n"
            f"[state]\nfix_type = \"rtk_fixed\"\n"
            f"[mavlink]\nendpoints = [{eps}]\n"
            + (f"signing_key_file = {json.dumps(str(signing_key))}\n" if signing_key else "") +
            f"[zenoh]\nendpoint = \"tcp/127.0.0.1:{zenoh_port}\"\n"
            + (f"namespace = {json.dumps(namespace)}\n" if namespace else "") +
            f"[loop]\nrate_hz = 50.0\npacing = \"{pacing}\"\ntime_scale = {time_scale!r}\nrt_priority = {rt_priority}\n[paths]\nlog_dir = \"{log_dir}\"\n"
            f"param_file = \"{param_dir or log_dir}/params-{sysid}.json\"\n[geodesy]\norigin_lat_deg = {origin[0]!r}\n"
            f"origin_lon_deg = {origin[1]!r}\n[params]\n{prm}\n")


class Swarm:
    def __init__(self, args) -> None:
        self.args = args
        self.procs: list[tuple[str, subprocess.Popen, Path]] = []
        self.stopping = False
        self.bridge = None  # the live view (--foxglove)

    def start(self, name: str, argv: list[str], log: Path) -> subprocess.Popen:
        f = open(log, "w")
        p = subprocess.Popen(argv, stdout=f, stderr=subprocess.STDOUT, text=True, start_new_session=True)
        self.procs.append((name, p, log))
        (log.parent / "pids.json").write_text(json.dumps({n: q.pid for n, q, _ in self.procs}, indent=1) + "\n")
        return p

    def wait_ready(self, name: str, p: subprocess.Popen, log: Path, timeout_s: float = 60.0, count: int = 1) -> None:
        """Until the process said "ready" ``count`` times (once per vessel it hosts)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if log.read_text(errors="replace").split().count("ready") >= count:
                return
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited with {p.returncode} while starting")
            time.sleep(0.05)
        raise RuntimeError(f"{name} not ready after {timeout_s:.0f} s")

    def dead(self) -> list[tuple[str, int, Path]]:
        return [(n, p.returncode, lg) for n, p, lg in self.procs if p.poll() is not None and p.returncode != 0]

    def stop_all(self) -> None:
        # autopilots first (they close their logs), the plant last; by PID, SIGINT then SIGKILL
        order = [x for x in self.procs if x[0] != "plant"] + [x for x in self.procs if x[0] == "plant"]
        for name, p, _ in order:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGINT)
        for name, p, _ in order:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                print(f"usv-swarm: {name} (pid {p.pid}) did not stop in 15 s: killed", file=sys.stderr)
                p.kill()
                p.wait()
        if self.bridge is not None:
            self.bridge.close()
            self.bridge = None

    def start_live_view(self, ports: InstancePorts, vessel_ids: list[int]) -> None:
        """--foxglove: the bridge from the vessels' zenoh viewer channels to a WebSocket server."""
        from gcs_tools.foxglove_live import FoxgloveBridge

        self.bridge = FoxgloveBridge(f"tcp/127.0.0.1:{ports.zenoh_port}", self.args.foxglove_port, vessel_ids,
                                     namespace=ports.zenoh_namespace)
        print(f"  live view: Foxglove WebSocket ws://127.0.0.1:{self.bridge.port} (Foxglove: Open connection)",
              flush=True)


def tail(path: Path, n: int = 15) -> str:
    lines = path.read_text(errors="replace").splitlines()
    return "\n".join("    " + line for line in lines[-n:])


_LOOP_CAUSES = (("failsafe_s", "in the leader-lost fail-safe"), ("state_stale_s", "on a stale own state (zero command)"))


def _seconds(s: float) -> str:
    """A duration as read: 0.1 s and up to 0.1 s, below to 0.01 s (one 50 Hz tick is 0.02 s)."""
    return f"{s:.1f}" if s >= 0.1 else f"{s:.2f}"


def _causes(loop: dict) -> str:
    """What a follower's loop went through that can keep it off its slot (metrics_from_logs)."""
    parts = [f"{_seconds(loop[key])} s of the run {what}" for key, what in _LOOP_CAUSES if loop[key] > 0.0]
    if loop["overruns"]:
        parts.append(f"{loop['overruns']} overrun{'' if loop['overruns'] == 1 else 's'}")
    return "; " + ", ".join(parts) if parts else ""


def summary_table(log_dir: Path, scenario: str) -> tuple[str, dict, bool]:
    from gcs_tools.logs import metrics_from_logs

    from sitl_plant.scenario import resolve
    from sitl_plant.verdict import steadiness, unsteady_reason

    m, _, _ = metrics_from_logs(log_dir, scenario)
    written = log_dir / "scenario.toml"  # the swarm's own; else the named scenario's bounds
    bounds = resolve(written if written.exists() else scenario).verdict
    (log_dir / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
    rows = ["sysid  final |l-l_d| m  final |phi-phi_d| rad  RMS dist m  RMS angle rad  peak u m/s  settle s  overruns  lateness p99 ms  converged"]
    ok_all = True
    from gcs_tools.logs import follower_logs, plant_line

    finals = {lg.sysid: lg for lg in follower_logs(log_dir) if lg.role == "follower"}
    why: list[str] = []  # each follower not converged: the bound it failed, and what the loop went through
    for vid, v in sorted(m["vessels"].items(), key=lambda kv: int(kv[0])):
        lg = finals[int(vid)]
        g = lg.geometry
        ok = lg.measured
        fd = abs(lg.dist_m[ok][-1] - g.dist_m)
        fa = abs(math.remainder(lg.angle_rad[ok][-1] - g.angle_rad, 2 * math.pi))
        loop = m["loop"][vid]
        st = steadiness(lg.t_s[ok], lg.dist_m[ok] - g.dist_m, bounds)  # the scenario's [verdict] rule
        reason = unsteady_reason(st, bounds)  # "": steady over a whole window
        conv = not reason
        ok_all &= conv
        rows.append(f"{vid:>5}  {fd:15.3f}  {fa:19.4f}  {v['rms_distance_m']:10.3f}  {v['rms_angle_rad']:13.4f}  "
                    f"{v['peak_u']:10.2f}  {v['settle_distance_s'] if v['settle_distance_s'] is not None else float('nan'):8.1f}  "
                    f"{loop['overruns']:8d}  {loop['lateness_p99_ms']:15.2f}  {'yes' if conv else 'NO'}")
        if not conv:
            why.append(f"  sysid {vid} not converged: {reason}{_causes(loop)}")
    rows += why
    plant = plant_line(log_dir)
    if plant is not None:
        rows.append(plant)
    for lg in finals.values():
        if not lg.complete or lg.files > 1:
            rows.append(f"  sysid {lg.sysid}: {lg.files} process start(s) joined"
                        + ("" if lg.complete else "; a log ends without its index (process killed), read up to its torn tail"))
    return "\n".join(rows), m, ok_all


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="usv-swarm", description=__doc__.split("\n\n")[0])
    add_version_flag(ap)
    ap.add_argument("--scenario", default="paper-line")
    ap.add_argument("-n", "--count", "--followers", dest="followers", type=positive_int, default=None, metavar="N",
                    help="number of followers (default: the scenario's)")
    ap.add_argument("-I", "--instance", type=non_negative_int, default=0, metavar="N",
                    help="instance number: every port + 10 I (peers + 100 I), so swarms never cross")
    ap.add_argument("--out", action="append", default=[], metavar="URL",
                    help="extra MAVLink output of every vessel, e.g. udp:127.0.0.1:14551 (repeatable)")
    ap.add_argument("-L", "--home", type=Home.parse, default=None, metavar="LAT,LON[,ALT,HEADING]",
                    help="origin of the local frame (deg), or CMAC / HORTEN; HEADING (deg from north) turns the "
                         "scene; ALT is ignored")
    ap.add_argument("-w", "--wipe", action="store_true", help="reset the saved parameters of this instance")
    ap.add_argument("--state-dir", default=None, help="where parameters persist (default: instance-<I>/ beside the run)")
    ap.add_argument("--lockstep", action="store_true", help="deterministic, faster than real time")
    ap.add_argument("--leader-link", default=None, metavar="SPEC",
                    help="real time: impair the leader's MAVLink link to each follower, e.g. "
                         "loss=0.1,latency_ms=100,rate_hz=5[,burst=2][,seed=12]")
    ap.add_argument("--speedup", type=positive_float, default=1.0, help="real time: sim seconds per wall second")
    ap.add_argument("--duration", type=positive_float, default=None, help="sim seconds (default: until Ctrl-C)")
    ap.add_argument("--log-dir", default=None, help="default logs/<timestamp>/")
    ap.add_argument("--gcs-port", type=int, default=14550, help="instance 0's GCS port")
    ap.add_argument("--zenoh-port", type=int, default=7447, help="instance 0's zenoh port")
    ap.add_argument("--peer-base-port", type=int, default=15600,
                    help="instance 0: follower <sysid> listens for the leader on base + sysid")
    ap.add_argument("--tcp-port", type=positive_int, default=TCP_PORT,
                    help=f"instance 0's first MAVLink TCP server (default {TCP_PORT}): sysid s on + s - 1, + 10 I")
    ap.add_argument("--signing-key", default=None, metavar="FILE",
                    help="MAVLink 2 signing for every vessel with this key (64 hex digits, 32 bytes or a passphrase, "
                         "as MAVProxy's `signing setup`): commands, parameter sets and the leader's telemetry "
                         "are then refused unsigned")
    ap.add_argument("--host-many", type=positive_int, default=1, metavar="K",
                    help="K followers per autopilot process (default 1: one process per vessel); each is still "
                         "its own MAVLink vehicle, zenoh participant and MCAP (autopilot/host_many.py)")
    ap.add_argument("--host-loop", choices=("shared", "threads"), default="shared",
                    help="with --host-many in real time: a process's vessels' ticks from one thread in deadline "
                         "order (shared, the default: autopilot/tick_scheduler.py) or a loop thread each (threads)")
    ap.add_argument("--rt-priority", type=int, choices=range(0, 100), default=0, metavar="N",
                    help="real time: every vessel's loop thread and the plant's at SCHED_RR priority N (1..99; needs CAP_SYS_NICE "
                         "or LimitRTPRIO, else each vessel warns and runs at normal priority; 0: off, the default)")
    ap.add_argument("--foxglove", type=positive_int, nargs="?", const=FOXGLOVE_PORT, default=None, metavar="PORT",
                    help=f"serve the viewer channels live over the Foxglove WebSocket protocol on instance 0's "
                         f"PORT (default {FOXGLOVE_PORT}) + 10 I; needs the foxglove extra")
    return ap


def parse_args(argv: list[str] | None):
    """build_parser().parse_args, with the value after -L/--home kept even when it starts with a
    minus (a southern latitude: ``-L -35.36,149.16``, as sim_vehicle.py takes it)."""
    rest, out = list(sys.argv[1:] if argv is None else argv), []
    while rest:
        arg = rest.pop(0)
        out.append(f"--home={rest.pop(0)}" if arg in ("-L", "--home") and rest else arg)
    return build_parser().parse_args(out)


def write_configs(a, log_dir: Path, scn, pacing: str, ports: InstancePorts, param_dir: Path) -> list[int]:
    """One vessel file per process: the relay of the plant's kinematic leader (sending to the GCS,
    the --out URLs and every follower's peer port) and one per follower; returns the follower ids."""
    scale = 1.0 if a.lockstep else float(a.speedup)  # the autopilots keep sim-time rates and ages
    origin = (scn.plant["origin_lat_deg"], scn.plant["origin_lon_deg"])
    ids = [f.vessel_id for f in scn.followers]
    gcs = [f"udpout:127.0.0.1:{ports.gcs_port}"] + extra_outputs(a.out)
    link = a.leader_link_cfg
    to_peer = [proxy_port(ports.peer_port(v)) if link else ports.peer_port(v) for v in ids]
    (log_dir / f"vessel-{scn.leader_id}.toml").write_text(vessel_toml(
        scn.leader_id, "virtual-leader", gcs + ports.tcp_endpoints(scn.leader_id) + [f"udpout:127.0.0.1:{p}" for p in to_peer],
        ports.zenoh_port, pacing, log_dir, origin, {}, scale, param_dir, ports.zenoh_namespace, a.signing_key,
        a.rt_priority))
    onboard = {**controller_params(scn), **(leader_link_params(link) if link else {})}
    for f in scn.followers:
        (log_dir / f"vessel-{f.vessel_id}.toml").write_text(vessel_toml(
            f.vessel_id, "follower",
            gcs + ports.tcp_endpoints(f.vessel_id) + [f"udpin:127.0.0.1:{ports.peer_port(f.vessel_id)}"],
            ports.zenoh_port, pacing, log_dir, origin, {"FOLL_SYSID": scn.leader_id, "FORM_DIST_M": f.geometry.dist_m,
                                      "FORM_ANG_DEG": math.degrees(f.geometry.angle_rad), **onboard}, scale, param_dir,
            ports.zenoh_namespace, a.signing_key, a.rt_priority))
    return ids


def autopilot_processes(log_dir: Path, leader_id: int, ids: list[int], host_many: int, host_loop: str = "shared"):
    """(name, argv, log, vessels) of each autopilot process: the leader's relay alone, then the
    followers one per process, or --host-many K of them per process (autopilot/host_many.py)."""
    out = [(f"autopilot {leader_id}", [_cmd("usv-autopilot"), "--config", str(log_dir / f"vessel-{leader_id}.toml")],
            log_dir / f"autopilot-{leader_id}.log", 1)]
    for k in range(0, len(ids), host_many):
        group = ids[k:k + host_many]
        files = [str(log_dir / f"vessel-{v}.toml") for v in group]
        if len(group) == 1:
            out.append((f"autopilot {group[0]}", [_cmd("usv-autopilot"), "--config", files[0]],
                        log_dir / f"autopilot-{group[0]}.log", 1))
        else:
            out.append((f"autopilots {group[0]}-{group[-1]}", [_cmd("usv-autopilot"), "--host-many", *files,
                                                                   "--host-loop", host_loop],
                        log_dir / f"autopilots-{group[0]}-{group[-1]}.log", len(group)))
    return out


def run_swarm(a, sw: Swarm, log_dir: Path, scn, ids: list[int], pacing: str, stop_flag: dict,
              ports: InstancePorts) -> int:
    """Start the plant, the leader's relay and the followers; wait for the end; 0, or 1 if one died."""
    plant_argv = [_cmd("usv-plant"), "--scenario", str(log_dir / "scenario.toml"), "--zenoh",
                  f"tcp/127.0.0.1:{ports.zenoh_port}", "--pacing", pacing, "--speedup", str(a.speedup), "--mcap",
                  str(log_dir / "plant.mcap"), "--wait-autopilots", str(len(ids)), "--wait-relays", "--wait-timeout", "60"]
    if ports.zenoh_namespace:
        plant_argv += ["--zenoh-namespace", ports.zenoh_namespace]
    if a.duration:
        plant_argv += ["--duration", str(a.duration)]
    if a.rt_priority and not a.lockstep:
        plant_argv += ["--rt-priority", str(a.rt_priority)]
    try:
        plant = sw.start("plant", plant_argv, log_dir / "plant.log")
        if a.foxglove is not None:  # before the vessels: their first STATUSTEXTs are served too
            sw.start_live_view(ports, [scn.leader_id] + ids)
        for i, vid in enumerate(ids if a.leader_link else []):  # the impaired leader link, one proxy each
            name = f"link proxy {vid}"
            p = sw.start(name, proxy_argv(a.leader_link_cfg, a.speedup, ports.peer_port(vid), scn.leader_id, i),
                         log_dir / f"link-proxy-{vid}.log")
            sw.wait_ready(name, p, log_dir / f"link-proxy-{vid}.log")
        started = [(name, sw.start(name, argv, lg), lg, n) for name, argv, lg, n in autopilot_processes(
            log_dir, scn.leader_id, ids, a.host_many, a.host_loop)]
        for name, p, lg, n in started:  # all started at once: the plant waits for every one (--wait-relays)
            sw.wait_ready(name, p, lg, count=n)
        sw.wait_ready("plant", plant, log_dir / "plant.log")
        print(f"ready: {len(ids)} followers + leader {scn.leader_id} ({pacing}), logs in {log_dir}")
        print(f"  ground station: QGroundControl on UDP {ports.gcs_port}, or "
              f"mavproxy.py --master=udpin:127.0.0.1:{ports.gcs_port}, or usv-gcs status --port {ports.gcs_port}",
              flush=True)
        served = [f"{v}: {ports.tcp_port(v)}" for v in [scn.leader_id] + ids if ports.tcp_port(v) is not None]
        print(f"  MAVLink TCP, one client each (e.g. mavproxy.py --master=tcp:127.0.0.1:PORT): {', '.join(served)}",
              flush=True)
        while stop_flag["sig"] is None:
            dead = sw.dead()
            if dead:
                for name, code, lg in dead:
                    print(f"usv-swarm: {name} died (exit {code}); last output:\n{tail(lg)}", file=sys.stderr)
                return 1
            if plant.poll() == 0:  # --duration reached
                return 0
            time.sleep(0.1)
    except RuntimeError as exc:
        print(f"usv-swarm: {exc}", file=sys.stderr)
        for name, p, lg in sw.procs:
            if p.poll() is not None:
                print(f"  {name} output:\n{tail(lg)}", file=sys.stderr)
        return 1
    return 0


def signing_key_path(arg: str | None) -> Path | None:
    """--signing-key: the one key every vessel signs with and checks (absolute: the vessel files
    live in the run folder). A missing or unreadable key is a mistake said before anything starts."""
    if arg is None:
        return None
    path = Path(arg).expanduser().resolve()
    try:
        if not path.read_bytes().strip():
            raise UserMistake(f"--signing-key {arg}: the file is empty")
        load_signing_key(path)
    except OSError as exc:
        raise UserMistake(f"--signing-key {arg}: cannot read it ({exc.strerror})") from None
    return path


def prepare(a, log_dir: Path):
    """The scenario at its home, the instance's ports (checked free) and parameter folder, the
    vessel files: (scenario, follower ids, ports). Raises UserMistake, ScenarioError, ValueError."""
    from sitl_plant.scenario import build, dump_toml

    a.leader_link_cfg = None
    if a.leader_link:
        from sitl_plant.process.link_proxy import parse_link_spec

        if a.lockstep:
            raise ValueError("--leader-link impairs the link in real time; it cannot be used with --lockstep")
        a.leader_link_cfg = parse_link_spec(a.leader_link)
    doc = formation_doc(a.scenario, a.followers)
    if a.home is not None:
        a.home.apply(doc)
    scn = build(copy.deepcopy(doc))
    ports = InstancePorts.of(a.instance, a.gcs_port, a.zenoh_port, a.peer_base_port, a.tcp_port)
    ports.check_free([f.vessel_id for f in scn.followers])
    ports.check_tcp_free([scn.leader_id] + [f.vessel_id for f in scn.followers])
    extra_outputs(a.out)  # a bad --out is a mistake found before anything is written
    a.signing_key = signing_key_path(a.signing_key)
    a.foxglove_port = None
    if a.foxglove is not None:
        from gcs_tools.foxglove_live import require_sdk

        require_sdk()  # without the extra: one line, exit 2, before anything starts
        a.foxglove_port = live_view_port(a.instance, a.foxglove)
    log_dir.mkdir(parents=True, exist_ok=True)
    param_dir = parameter_dir(log_dir, a.instance, a.state_dir, a.wipe)
    (log_dir / "scenario.toml").write_text(dump_toml(doc))
    ids = write_configs(a, log_dir, scn, "lockstep" if a.lockstep else "realtime", ports, param_dir)
    return scn, ids, ports


def main(argv: list[str] | None = None) -> int:
    return run("usv-swarm", _main, argv)


def _main(argv: list[str] | None) -> int:
    a = parse_args(argv)
    from sitl_plant.scenario import ScenarioError

    log_dir = Path(a.log_dir or Path("logs") / datetime.now().strftime("%Y%m%d-%H%M%S")).resolve()
    try:
        scn, ids, ports = prepare(a, log_dir)
    except (ScenarioError, ValueError) as exc:
        print(f"usv-swarm: error: {exc}", file=sys.stderr)
        return 2
    pacing = "lockstep" if a.lockstep else "realtime"
    sw = Swarm(a)
    stop_flag = {"sig": None}

    def on_signal(signum, frame):
        stop_flag["sig"] = signum

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        rc = run_swarm(a, sw, log_dir, scn, ids, pacing, stop_flag, ports)
    finally:
        sw.stop_all()
    bad = [(n, p.returncode) for n, p, _ in sw.procs if p.returncode not in (0, None)]
    if bad and rc == 0:
        print(f"usv-swarm: unclean exits: {bad}", file=sys.stderr)
        rc = 1
    try:
        table, _, ok = summary_table(log_dir, scn.name)
        print(f"\nsummary ({scn.name}, {len(ids)} followers, {pacing}); metrics in {log_dir}/metrics.json")
        print(table)
    except (FileNotFoundError, KeyError, IndexError, ValueError) as exc:
        print(f"usv-swarm: no summary: {exc}", file=sys.stderr)
        rc = rc or 1
    return rc


if __name__ == "__main__":
    sys.exit(main())
