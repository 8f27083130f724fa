"""``usv-autopilot``: one vessel's autopilot process.

    usv-autopilot --config VESSEL.toml [--sysid N] [--role R] [--endpoint EP ...] [--zenoh EP]
                  [--rate-hz HZ] [--pacing realtime|lockstep] [--log-dir DIR] [--param-file FILE]
    usv-autopilot --config VESSEL.toml --check-config      validate, print, exit 0 (ok) or 2
    usv-autopilot --host-many A.toml B.toml ... [--host-loop shared|threads] [--check-config]
                  several vessels, one process (SITL swarms on few cores: autopilot/host_many.py;
                  the other flags do not apply)
    usv-autopilot --version

Exit codes: 0 clean stop (SIGINT/SIGTERM: MCAP closed), 2 bad configuration (one line per field)
or another user's mistake (missing file, busy port: one line, no traceback), 1 a valid
configuration the machine refuses at start (log dir not creatable, MAVLink port in use; one line).
"""

from __future__ import annotations

import argparse
import logging
import signal
import sys
from pathlib import Path

from autopilot.config import ConfigError, load
from autopilot.console_script import Parser, add_version_flag, run


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="usv-autopilot", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", help="vessel TOML file")
    ap.add_argument("--host-many", nargs="+", metavar="VESSEL.toml",
                    help="several vessels in this one process, each its own vehicle, zenoh participant and MCAP")
    ap.add_argument("--host-loop", choices=("shared", "threads"), default=None,
                    help="with --host-many: the real-time vessels' ticks from one thread in deadline order "
                         "(shared, the default) or a loop thread each (threads)")
    ap.add_argument("--check-config", action="store_true", help="validate the configuration and exit")
    add_version_flag(ap)
    ap.add_argument("--sysid", type=int)
    ap.add_argument("--role", choices=("follower", "leader", "virtual-leader"))
    ap.add_argument("--endpoint", action="append", help="MAVLink endpoint (repeatable; replaces the file's list)")
    ap.add_argument("--zenoh", help="zenoh endpoint to connect to")
    ap.add_argument("--rate-hz", type=float)
    ap.add_argument("--pacing", choices=("realtime", "lockstep"))
    ap.add_argument("--log-dir")
    ap.add_argument("--param-file")
    ap.add_argument("--log-level", default="INFO")
    return ap


def _absolute(path: str | None) -> str | None:
    return None if path is None else str(Path(path).resolve())


def main(argv: list[str] | None = None) -> int:
    return run("usv-autopilot", _main, argv)


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    who = " %(threadName)s" if args.host_many else ""  # several vessels: which one said it
    logging.basicConfig(level=args.log_level.upper(), stream=sys.stderr,
                        format=f"%(asctime)s %(name)s{who} %(levelname)s %(message)s")
    if args.host_many:
        return _host_many(args)
    if args.host_loop is not None:
        print("usv-autopilot: error: --host-loop applies to --host-many only", file=sys.stderr)
        return 2
    if not args.config:
        print("usv-autopilot: error: --config FILE (or --host-many FILE ...) is required", file=sys.stderr)
        return 2
    over = {k: v for k, v in {
        "vehicle.sysid": args.sysid, "vehicle.role": args.role, "mavlink.endpoints": args.endpoint,
        "zenoh.endpoint": args.zenoh, "loop.rate_hz": args.rate_hz, "loop.pacing": args.pacing,
        # paths given here are relative to where the command runs (the file's own, to the file)
        "paths.log_dir": _absolute(args.log_dir), "paths.param_file": _absolute(args.param_file)}.items()
        if v is not None}
    try:
        cfg = load(args.config, over)
    except ConfigError as exc:
        for p in exc.problems:
            print(f"usv-autopilot: config error: {p}", file=sys.stderr)
        return 2
    if args.check_config:
        print(f"{args.config}: ok (sysid {cfg.sysid}, {cfg.role.value}, {cfg.rate_hz:g} Hz {cfg.pacing.value}, "
              f"{len(cfg.endpoints)} MAVLink endpoint(s), zenoh {cfg.zenoh_endpoint})")
        return 0
    from autopilot.process import AutopilotProcess

    try:
        proc = AutopilotProcess(cfg)
    except OSError as exc:  # the log dir or a MAVLink port the machine refuses: say so, nothing left running
        print(f"usv-autopilot: cannot start: {exc}", file=sys.stderr)
        return 1

    def on_signal(signum, frame):
        proc.request_stop()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        return proc.run()
    finally:
        proc.close()


def _host_many(args) -> int:
    from autopilot.host_many import check_unique, run_many

    if args.config or any(getattr(args, k) is not None for k in OVERRIDES):
        print("usv-autopilot: error: --host-many takes vessel files only (no --config or overrides)", file=sys.stderr)
        return 2
    cfgs, problems = [], []
    for path in args.host_many:
        try:
            cfgs.append(load(path, {}))
        except ConfigError as exc:
            problems += [f"{path}: {p}" for p in exc.problems]
    problems += check_unique(cfgs) if not problems else []
    for p in problems:
        print(f"usv-autopilot: config error: {p}", file=sys.stderr)
    if problems:
        return 2
    if args.check_config:
        print(f"{len(cfgs)} vessels ok (sysids {', '.join(str(c.sysid) for c in cfgs)})")
        return 0
    return run_many(cfgs, loop_threads=args.host_loop == "threads")


OVERRIDES = ("sysid", "role", "endpoint", "zenoh", "rate_hz", "pacing", "log_dir", "param_file")


if __name__ == "__main__":
    sys.exit(main())
