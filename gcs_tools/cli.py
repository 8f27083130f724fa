"""``usv-gcs``: a small ground station for scripts and terminals.

    usv-gcs [--port 14550] [--timeout S] status [--once] [--listen S]
    usv-gcs param list|get NAME|set NAME VALUE --sysid N
    usv-gcs mode MANUAL|HOLD|FOLLOW|AUTO --sysid N
    usv-gcs arm|disarm --sysid N
    usv-gcs formation --sysid N --distance M --angle DEG
    usv-gcs report LOGDIR [--out DIR]

--port and --timeout are accepted after the subcommand too. It listens on the UDP port the
vehicles send to (udpin; QGroundControl or MAVProxy must not hold the same port) and answers each
vehicle on the address it heard it from. Exit codes: 0 done, 1 nothing answered / refused (with
the reason), 2 bad arguments or a user's mistake (busy port,
missing file: one line, no traceback).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import struct
import sys
import time
from pathlib import Path

from autopilot.console_script import Parser, PortBusy, add_version_flag, run

os.environ.setdefault("MAVLINK20", "1")

MODES = {"MANUAL": 0, "HOLD": 4, "FOLLOW": 6, "AUTO": 10}  # ArduRover numbers (autopilot/vehicle_modes.py)
MODE_NAMES = {v: k for k, v in MODES.items()}


class Gcs:
    def __init__(self, port: int, timeout_s: float) -> None:
        from pymavlink import mavutil

        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190,
                                               dialect="common")
        self.timeout_s = timeout_s
        self.addr: dict[int, tuple] = {}
        self.vehicles: dict[int, dict] = {}

    def recv(self, types=None, timeout_s: float = 0.2):
        m = self.conn.recv_match(type=types, blocking=True, timeout=timeout_s)
        if m is not None and m.get_type() != "BAD_DATA":
            sid = m.get_srcSystem()
            self.addr[sid] = self.conn.last_address
            v = self.vehicles.setdefault(sid, {"first_s": time.monotonic()})
            v["last_s"] = time.monotonic()
            t = m.get_type()
            if t == "HEARTBEAT":
                v["mode"] = MODE_NAMES.get(m.custom_mode, str(m.custom_mode))
                v["armed"] = bool(m.base_mode & 128)
                v["state"] = m.system_status
            elif t == "GLOBAL_POSITION_INT":
                v.update(lat=m.lat * 1e-7, lon=m.lon * 1e-7, speed=math.hypot(m.vx, m.vy) / 100.0, hdg=m.hdg / 100.0)
            elif t == "NAMED_VALUE_FLOAT" and m.name in ("FORM_DERR", "FORM_AERR"):
                v[m.name] = m.value
        return m

    def wait_for(self, sysid: int) -> None:
        end = time.monotonic() + self.timeout_s
        while sysid not in self.addr and time.monotonic() < end:
            self.recv(timeout_s=0.2)
        if sysid not in self.addr:
            raise TimeoutError(f"no vehicle with sysid {sysid} heard within {self.timeout_s:g} s")

    def to(self, sysid: int):
        self.wait_for(sysid)
        self.conn.last_address = self.addr[sysid]
        return self.conn.mav

    def expect(self, sysid: int, types, cond=lambda m: True, timeout_s: float | None = None):
        end = time.monotonic() + (timeout_s or self.timeout_s)
        while time.monotonic() < end:
            m = self.recv(types, 0.2)
            if m is not None and m.get_srcSystem() == sysid and cond(m):
                return m
        return None


def _param_value(m) -> float | int:
    return int(m.param_value) if m.param_type != 9 else m.param_value


def cmd_status(g: Gcs, a) -> int:
    def table() -> str:
        rows = [f"{'sysid':>5} {'mode':>7} {'armed':>5} {'lat':>11} {'lon':>11} {'speed':>6} {'hdg':>6} "
                f"{'d err m':>8} {'a err rad':>9} {'age s':>6}"]
        now = time.monotonic()
        for sid, v in sorted(self_vehicles().items()):
            rows.append(f"{sid:5d} {v.get('mode', '?'):>7} {('yes' if v.get('armed') else 'no'):>5} "
                        f"{v.get('lat', float('nan')):11.6f} {v.get('lon', float('nan')):11.6f} "
                        f"{v.get('speed', float('nan')):6.2f} {v.get('hdg', float('nan')):6.1f} "
                        f"{v.get('FORM_DERR', float('nan')):8.3f} {v.get('FORM_AERR', float('nan')):9.4f} "
                        f"{now - v['last_s']:6.1f}")
        return "\n".join(rows)

    def self_vehicles():
        return {k: v for k, v in g.vehicles.items() if k != 255}

    if a.once:
        end = time.monotonic() + a.listen
        while time.monotonic() < end:
            g.recv(timeout_s=0.1)
        if not self_vehicles():
            print(f"usv-gcs: no vehicle heard on UDP port {a.port} in {a.listen:g} s", file=sys.stderr)
            return 1
        print(table())
        return 0
    try:
        last = 0.0
        while True:
            g.recv(timeout_s=0.1)
            if time.monotonic() - last >= a.interval:
                last = time.monotonic()
                print("\x1b[2J\x1b[H" + table() if sys.stdout.isatty() else table() + "\n", flush=True)
    except KeyboardInterrupt:
        return 0


def cmd_param(g: Gcs, a) -> int:
    sid = a.sysid
    if a.action == "list":
        g.to(sid).param_request_list_send(sid, 1)
        seen, count = {}, None
        end = time.monotonic() + g.timeout_s
        while time.monotonic() < end and (count is None or len(seen) < count):
            m = g.expect(sid, "PARAM_VALUE", timeout_s=0.5)
            if m is not None:
                seen[m.param_index], count = m, m.param_count
                end = time.monotonic() + g.timeout_s
        if not seen:
            print(f"usv-gcs: sysid {sid} sent no parameters", file=sys.stderr)
            return 1
        for i in sorted(seen):
            print(f"{seen[i].param_id:16s} {_param_value(seen[i])}")
        if count is not None and len(seen) < count:
            print(f"usv-gcs: got {len(seen)} of {count} parameters", file=sys.stderr)
            return 1
        return 0
    name = a.name.upper()
    if a.action == "get":
        g.to(sid).param_request_read_send(sid, 1, name.encode(), -1)
        m = g.expect(sid, "PARAM_VALUE", lambda m: m.param_id == name)
        if m is None:
            print(f"usv-gcs: no value for {name} from sysid {sid} (unknown parameter?)", file=sys.stderr)
            return 1
        print(f"{name} {_param_value(m)}")
        return 0
    # set: learn the type first, then send as a C_CAST value of that type
    g.to(sid).param_request_read_send(sid, 1, name.encode(), -1)
    cur = g.expect(sid, "PARAM_VALUE", lambda m: m.param_id == name)
    if cur is None:
        print(f"usv-gcs: sysid {sid} has no parameter {name}", file=sys.stderr)
        return 1
    try:
        value = float(a.value)
    except ValueError:
        print(f"usv-gcs: {a.value!r} is not a number", file=sys.stderr)
        return 2
    g.to(sid).param_set_send(sid, 1, name.encode(), value, cur.param_type)
    echo, why = None, None
    end = time.monotonic() + g.timeout_s
    while echo is None and time.monotonic() < end:
        m = g.recv(["PARAM_VALUE", "STATUSTEXT"], 0.2)
        if m is None or m.get_srcSystem() != sid:
            continue
        if m.get_type() == "STATUSTEXT":
            why = m.text
        elif m.param_id == name:
            echo = m
    if echo is None:
        print(f"usv-gcs: no echo of {name} from sysid {sid}", file=sys.stderr)
        return 1
    got = _param_value(echo)
    if struct.unpack("<f", struct.pack("<f", value))[0] != float(got):
        print(f"usv-gcs: {name} refused, still {got}" + (f": {why}" if why else ""), file=sys.stderr)
        return 1
    print(f"{name} {got}")
    return 0


def _command(g: Gcs, sid: int, command: int, *params) -> int:
    p = list(params) + [0.0] * (7 - len(params))
    g.to(sid).command_long_send(sid, 1, command, 0, *p)
    reasons = []  # the STATUSTEXTs that come with a refusal ("PreArm: ...", "mode RTL not available ...")

    def is_ack(m) -> bool:
        if m.get_type() == "STATUSTEXT":
            reasons.append(m.text)
            return False
        return m.command == command

    ack = g.expect(sid, ["COMMAND_ACK", "STATUSTEXT"], is_ack)
    if ack is None:
        print(f"usv-gcs: no COMMAND_ACK from sysid {sid}", file=sys.stderr)
        return 1
    if ack.result != 0:
        why = "; ".join(reasons)
        print(f"usv-gcs: sysid {sid} refused command {command} (MAV_RESULT {ack.result})" + (f": {why}" if why else ""),
              file=sys.stderr)
        return 1
    return 0


def cmd_mode(g: Gcs, a) -> int:
    mode = MODES.get(a.mode.upper())
    if mode is None:
        print(f"usv-gcs: mode must be one of {', '.join(MODES)}", file=sys.stderr)
        return 2
    rc = _command(g, a.sysid, 176, 1, mode)
    if rc == 0 and g.expect(a.sysid, "HEARTBEAT", lambda m: m.custom_mode == mode) is None:
        print(f"usv-gcs: heartbeat of {a.sysid} does not show {a.mode.upper()}", file=sys.stderr)
        return 1
    return rc


def cmd_arm(g: Gcs, a) -> int:
    return _command(g, a.sysid, 400, 1.0 if a.cmd == "arm" else 0.0)


def cmd_formation(g: Gcs, a) -> int:
    for name, value in (("FORM_DIST_M", a.distance), ("FORM_ANG_DEG", a.angle)):
        rc = cmd_param(g, argparse.Namespace(sysid=a.sysid, action="set", name=name, value=str(value)))
        if rc:
            return rc
    return 0


def cmd_report(a) -> int:
    from gcs_tools.logs import metrics_from_logs
    from sitl_plant.study.figures import write_figures

    log_dir = Path(a.logdir)
    out = Path(a.out) if a.out else log_dir / "report"
    try:
        m, res, scn = metrics_from_logs(log_dir, log_dir.name)
    except FileNotFoundError as exc:
        print(f"usv-gcs: {exc}", file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n")
    write_figures(res, scn, out, title="SITL run from MCAP")
    print(json.dumps(m, indent=2))
    print(f"wrote {out}/metrics.json and figures", file=sys.stderr)
    return 0


def _global_options(with_defaults: bool) -> argparse.ArgumentParser:
    """--port and --timeout, accepted before and after the subcommand (``usv-gcs status --port N``,
    as usv-swarm prints it): after it, only a value actually given overrides the one before."""
    g = Parser(add_help=False)

    def default(value):
        return value if with_defaults else argparse.SUPPRESS

    g.add_argument("--port", type=int, default=default(14550), help="UDP port the vehicles send to (default 14550)")
    g.add_argument("--timeout", type=float, default=default(5.0), help="seconds to wait for an answer (default 5)")
    return g


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="usv-gcs", description=__doc__.split("\n\n")[0], parents=[_global_options(True)])
    add_version_flag(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    after = [_global_options(False)]
    s = sub.add_parser("status", parents=after)
    s.add_argument("--once", action="store_true")
    s.add_argument("--listen", type=float, default=3.0, help="--once: seconds to listen")
    s.add_argument("--interval", type=float, default=1.0)
    p = sub.add_parser("param", parents=after)
    p.add_argument("action", choices=("list", "get", "set"))
    p.add_argument("name", nargs="?")
    p.add_argument("value", nargs="?")
    p.add_argument("--sysid", type=int, required=True)
    m = sub.add_parser("mode", parents=after)
    m.add_argument("mode")
    m.add_argument("--sysid", type=int, required=True)
    for c in ("arm", "disarm"):
        sub.add_parser(c, parents=after).add_argument("--sysid", type=int, required=True)
    f = sub.add_parser("formation", parents=after)
    f.add_argument("--sysid", type=int, required=True)
    f.add_argument("--distance", type=float, required=True)
    f.add_argument("--angle", type=float, required=True, help="degrees from the leader's heading, + starboard")
    r = sub.add_parser("report")
    r.add_argument("logdir")
    r.add_argument("--out")
    return ap


def main(argv: list[str] | None = None) -> int:
    return run("usv-gcs", _main, argv)


def _main(argv: list[str] | None) -> int:
    a = build_parser().parse_args(argv)
    if a.cmd == "report":
        return cmd_report(a)
    if a.cmd == "param" and ((a.action in ("get", "set") and not a.name) or (a.action == "set" and a.value is None)):
        print("usv-gcs: param get NAME / param set NAME VALUE", file=sys.stderr)
        return 2
    try:
        g = Gcs(a.port, a.timeout)
    except OSError as exc:
        raise PortBusy(f"cannot listen on UDP {a.port}: {exc.strerror} (QGroundControl, MAVProxy or another "
                       "usv-gcs on it?)") from exc
    try:
        fn = {"status": cmd_status, "param": cmd_param, "mode": cmd_mode, "arm": cmd_arm, "disarm": cmd_arm,
              "formation": cmd_formation}[a.cmd]
        return fn(g, a)
    except TimeoutError as exc:
        print(f"usv-gcs: {exc}", file=sys.stderr)
        return 1
    finally:
        g.conn.close()


if __name__ == "__main__":
    sys.exit(main())
