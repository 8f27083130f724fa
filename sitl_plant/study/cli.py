"""``usv-sim``: in-process simulation of formation scenarios.

    usv-sim run SCENARIO [--preset paper|practical] [--set key=value ...] --out DIR
    usv-sim reproduce --out DIR [--jobs N] [--quick] [--robustness] [--engine batch|one-run]
                      [--scheduler tcp://HOST:8786]
    usv-sim robustness --out DIR [--jobs N] [--quick] [--cells a,b] [--poses N] [--engine batch|one-run]
                       [--scheduler tcp://HOST:8786]
    usv-sim list                 built-in scenarios and their presets
    usv-sim params               the controller parameter table (markdown)

Exit codes: 0 success (run: stable), 2 bad input (scenario, preset, override) or another user's
mistake (missing file, closed pipe, missing extra, a --scheduler that does not answer: one line,
no traceback), 3 run unstable.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from autopilot.console_script import Parser, UserMistake, add_version_flag, positive_int, run
from sitl_plant.scenario import ScenarioError, builtin_names, load_document


def _progress_printer(label: str):
    tty = sys.stderr.isatty()
    state = {"last": -1}

    def show(frac: float) -> None:
        pct = int(frac * 100)
        if tty:
            bar = "#" * (pct // 4)
            sys.stderr.write(f"\r{label} [{bar:<25}] {pct:3d}%")
            sys.stderr.flush()
        elif pct // 25 != state["last"]:
            state["last"] = pct // 25
            sys.stderr.write(f"{label}: {pct}%\n")

    return show


def cmd_run(args) -> int:
    from .runner import Job, default_preset, run_job

    preset = args.preset if args.preset is not None else default_preset(args.scenario)
    job = Job(args.scenario, preset, tuple(args.set), args.out, figures=not args.no_figures)
    metrics = run_job(job, progress=_progress_printer(f"{args.scenario}"))
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    summary = {k: v for k, v in metrics.items() if k not in ("overrides", "tag")}
    print(json.dumps(summary, indent=2))
    for vid, reason in sorted(metrics.get("unsteady", {}).items()):
        print(f"follower {vid} not converged: {reason}", file=sys.stderr)
    print(f"wrote {args.out}/metrics.json, timeseries.npz, scenario.json"
          + ("" if args.no_figures else ", trajectories/errors/velocities/forces (.png .svg .pdf)"), file=sys.stderr)
    return 0 if metrics["stable"] else 3


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    return reproduce(args.out, jobs=args.jobs, quick=args.quick, robustness=args.robustness, engine=args.engine,
                     scheduler=args.scheduler)


def cmd_robustness(args) -> int:
    from .robustness import robustness

    cells = [c.strip() for c in args.cells.split(",")] if args.cells else None
    try:
        return robustness(args.out, jobs=args.jobs, quick=args.quick, cells=cells, poses=args.poses,
                          engine=args.engine, scheduler=args.scheduler)
    except ValueError as exc:
        print(f"usv-sim: error: {exc}", file=sys.stderr)
        return 2


def cmd_list(args) -> int:
    for name in builtin_names():
        doc = load_document(name)
        presets = ", ".join(sorted(doc.get("presets", {}))) or "-"
        print(f"{name:16s} presets: {presets:22s} {doc.get('description', '')}")
    return 0


def cmd_params(args) -> int:
    from autopilot.control.params import markdown_table

    print(markdown_table())
    return 0


def _engine_flag(ap) -> None:
    ap.add_argument("--engine", choices=("batch", "one-run"), default="batch",
                    help="batch: runs that share a scenario integrate together (sitl_plant/study/batch_jobs.py; "
                         "runs that cannot are named on stderr); one-run: every run alone")
    from .cluster import scheduler_address  # no dask: that is imported only when the flag is given

    ap.add_argument("--scheduler", type=scheduler_address, default=None, metavar="tcp://HOST:8786",
                    help="run the batches and runs on this dask.distributed scheduler's workers (the dist "
                         "extra; every worker host needs the project installed) instead of local processes; "
                         "--jobs then sets how many tasks the plan cuts (default: the cluster's threads)")


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="usv-sim", description=__doc__.split("\n\n")[0])
    add_version_flag(ap)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="simulate one scenario")
    r.add_argument("scenario", help="built-in name (paper-line, paper-circle) or a TOML file")
    r.add_argument("--preset", default=None, help="preset table of the scenario (default: paper, when present)")
    r.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override any field, e.g. control.rate_hz=50, controller.virtual=backstepping, followers.2.x_m=3")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    r.set_defaults(fn=cmd_run)
    p = sub.add_parser("reproduce", help="the paper's scenarios x controllers, sweeps, batch -> REPORT.md")
    p.add_argument("--out", required=True)
    p.add_argument("--jobs", type=positive_int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--quick", action="store_true", help="shorter runs and fewer sweep points (smoke test)")
    p.add_argument("--robustness", action="store_true", help="also the robustness envelope (section 7; long)")
    _engine_flag(p)
    p.set_defaults(fn=cmd_reproduce)
    b = sub.add_parser("robustness", help="success rate and errors under impairments, random poses -> ROBUSTNESS.md")
    b.add_argument("--out", required=True)
    b.add_argument("--jobs", type=positive_int, default=None, help="worker processes (default: all cores)")
    b.add_argument("--quick", action="store_true", help="2 poses per cell, 40 s runs (smoke test)")
    b.add_argument("--cells", default=None, help="comma-separated cells (default: all; see robustness_cells.py)")
    b.add_argument("--poses", type=positive_int, default=None, help="random poses per cell and scenario (default 50; quick 2)")
    _engine_flag(b)
    b.set_defaults(fn=cmd_robustness)
    sub.add_parser("list", help="built-in scenarios").set_defaults(fn=cmd_list)
    sub.add_parser("params", help="controller parameter table").set_defaults(fn=cmd_params)
    return ap


def _writable_dir(path: Path) -> None:
    path.mkdir(parents=True, exist_ok=True)  # FileNotFoundError / PermissionError: one line, exit 2
    if not os.access(path, os.W_OK | os.X_OK):
        raise UserMistake(f"--out {path}: not writable")


def main(argv: list[str] | None = None) -> int:
    return run("usv-sim", _main, argv)


def _main(argv: list[str] | None) -> int:
    args = build_parser().parse_args(argv)
    if getattr(args, "out", None):  # before any run: an output folder it cannot write is a mistake now
        _writable_dir(Path(args.out))
    try:
        return args.fn(args)
    except ScenarioError as exc:
        print(f"usv-sim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\nusv-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
