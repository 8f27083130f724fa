"""The benchmark runner: every figure beside its baseline measured in the same run.

    .venv/bin/python tests/benchmarks/run.py [--quick] [--only NAME[,NAME...]] [--json out.json]

Prints a Markdown table (median, p99 and max over the samples of each figure, and the median of
each baseline) and writes the same as JSON. Benchmarks (``--only``; all by default):

  controller  us per FormationController.update, paper and practical presets | a no-op call
  loop        us per autopilot tick beyond the control law (bench_loop_tick.py) | the law itself, and
              the same ticks' library calls (decode, serialize, frame, send, put, record) replayed
              without the loop's logic (the floor); the same ticks paced 20 ms apart, as the loop
              runs them (cold caches: 3-4x dearer here)
  plant       us per vessel per plant step, N vessels | a per-vessel loop of the same step; us per
              vessel for the messages a physics tick records (plant_messages.py) | that step
  publish     states/s the plant's publication sustains over zenoh | N = 1
  sea         1000 hulls, every load on (waves, gusty wind, current): PlantCore pace, and the plant
              process's 10 Hz states received by a zenoh subscriber | the same with the loads
              evaluated at every RK4 stage (load_rate_hz = 0); the numpy floor (the bare RK4 of
              eq. (1), and the sin and cos of every wave phase at the load rate); 100 hulls in --quick
  lockstep    lockstep swarm of real processes, 2 followers: pace (sim s per wall s) and start-up |
              bare zenoh ping-pong (floor), in-process simulator (ceiling), one process's imports
  lockstep20  the same with 20 followers, one process each and --host-many 10 (not in --quick)
  realtime    real-time loop lateness at 50 Hz | a bare sleep loop's lateness (not in --quick)
  scale20     20 real-time followers (usv-swarm) for 60 s: each follower's loop lateness p99, overruns,
              plant overruns, RSS per vessel; one process per vessel at normal scheduling and at
              SCHED_RR 20, and --host-many 10 at SCHED_RR 20 with a loop thread per vessel and with
              the ticks from one thread (tick_scheduler.py) (not in --quick)
  scale50     50 followers, one process per vessel and --host-many 25 (threads, one thread), all at
              SCHED_RR 20 (not in --quick)
  ingress     CPU per fuzzed MAVLink datagram through a follower's link, screened | the header screen
              alone, no screen (every datagram parsed), a bare recvfrom loop (bench_ingress.py)

Samples are per call for the micro benchmarks and per repeat for the process-level ones
(``--repeat``). Not part of the default test run; tests/test_benchmarks.py runs a cheap one.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))  # tests/: shared helpers


@dataclass
class Stats:
    name: str
    median: float
    p99: float
    max: float
    n: int

    @classmethod
    def of(cls, name: str, samples: list[float]) -> "Stats":
        s = sorted(samples)
        return cls(name, statistics.median(s), s[min(len(s) - 1, int(0.99 * len(s)))], s[-1], len(s))


@dataclass
class Figure:
    name: str
    unit: str
    stats: Stats
    baselines: list[Stats] = field(default_factory=list)
    target: str = ""
    met: bool | None = None  # None: no target

    def as_json(self) -> dict:
        d = asdict(self)
        d.update(d.pop("stats"))
        return d


def figure(name, unit, samples, baselines=(), target="", met=None) -> Figure:
    return Figure(name, unit, Stats.of(name, samples), [Stats.of(n, s) for n, s in baselines], target, met)


def bench_controller(a) -> list[Figure]:
    from bench_core import bench_controller as run

    n = 2000 if a.quick else 20000
    base = run(None, n)
    out = []
    for preset in ("paper", "practical"):
        s = run(preset, n)
        out.append(figure(f"controller update, {preset}", "us", s, [("no-op call", base)], "median <= 8 us",
                          statistics.median(s) <= 8.0))
    return out


def bench_loop(a) -> list[Figure]:
    from bench_loop_tick import measure

    s = measure(1000 if a.quick else 10000)
    floor = measure(1000 if a.quick else 5000, floor=True)["floor"]  # apart: capturing costs the tick
    out = []
    for clock in ("", "_cpu"):
        what = " (thread CPU)" if clock else ""
        x = Stats.of("", s["overhead" + clock])
        replayed = [] if clock else [("its library calls replayed without the loop (floor)", floor)]
        out += [figure(f"autopilot tick beyond the law{what}", "us", s["overhead" + clock],
                       [("control law", s["control" + clock]), *replayed], "p50 <= 60 us, p99 <= 200 us",
                       x.median <= 60.0 and x.p99 <= 200.0),
                figure(f"leader MAVLink rx per tick{what}", "us", s["leader_rx" + clock])]
    # The same ticks 20 ms apart, as the 50 Hz loop runs them: what a vessel takes from the CPU
    p = measure(150 if a.quick else 1000, pace_s=0.02)
    out += [figure("autopilot tick beyond the law, paced at 50 Hz (thread CPU)", "us", p["overhead_cpu"],
                   [("control law, paced", p["control_cpu"]), ("back to back", s["overhead_cpu"])]),
            figure("leader MAVLink rx per tick, paced at 50 Hz (thread CPU)", "us", p["leader_rx_cpu"])]
    return out


def bench_plant(a) -> list[Figure]:
    from bench_core import bench_plant as looped
    from bench_plant import bench_messages, bench_step

    out = []
    for n in (1, 10) if a.quick else (1, 10, 100, 1000):
        base = [looped(min(n, 100), max(20, 2000 // min(n, 100)), True) for _ in range(3)]
        step = bench_step(n, 3 if a.quick else 5)
        out.append(figure(f"plant step, N = {n}", "us/vessel", step, [("per-vessel loop", base)]))
        if n in (10, 100):
            out.append(figure(f"plant messages of a tick, N = {n}", "us/vessel", bench_messages(n, 3 if a.quick else 5),
                              [("plant step", step)]))
    return out


def bench_publish(a) -> list[Figure]:
    from bench_plant import bench_publish as run
    from plantproc import free_port

    base = [run(1, free_port(), 1.0)[0] for _ in range(a.repeat)]
    out = []
    for n in (10, 100) if a.quick else (10, 100, 1000):
        rates, shares = zip(*(run(n, free_port(), 1.0 if a.quick else 2.0) for _ in range(a.repeat)))
        out.append(figure(f"state publish, N = {n}", "states/s", list(rates), [("N = 1", base)],
                          "received >= 99 %", min(shares) >= 0.99))
    return out


def bench_sea(a) -> list[Figure]:
    from bench_plant import bench_process_publish, bench_sea_pace, sea_floor_pace

    from sitl_plant.physics.environment import DEFAULT_LOAD_RATE_HZ as rate

    n = 100 if a.quick else 1000
    wall, cpu = bench_sea_pace(n, rate, 1.0 if a.quick else 2.0, 3)
    base_wall, base_cpu = bench_sea_pace(n, 0.0, 0.05, 3)  # today's every-step path: ~1 s a step at N = 1000
    floor = sea_floor_pace(n, rate)
    out = [figure(f"plant pace, {n} hulls, every load on", "x real time", wall,
                  [("every-step loads", base_wall), ("numpy floor: bare RK4 + the wave phases' sin, cos", floor)],
                  ">= 20x", min(wall) >= 20.0),
           figure(f"plant pace, {n} hulls, every load on (CPU time)", "x real time", cpu,
                  [("every-step loads", base_cpu)])]
    runs = [bench_process_publish(n, rate, 3.0 if a.quick else 10.0) for _ in range(a.repeat)]
    base = [bench_process_publish(n, 0.0, 0.2)]  # two state ticks: the every-step path is far from real time
    need = 0.99 * 10.0 * (n + 1)  # + the leader
    out.append(figure(f"plant process, {n + 1} states at 10 Hz, received", "states/s",
                      [r["received_per_s"] for r in runs], [("every-step loads", [r["received_per_s"] for r in base])],
                      f">= {need:.0f}/s (99 % of 10 Hz)", min(r["received_per_s"] for r in runs) >= need))
    out.append(figure(f"plant process, {n + 1} states at 10 Hz, share received", "%", [100 * r["share"] for r in runs],
                      [("every-step loads", [100 * r["share"] for r in base])], ">= 99 %",
                      min(r["share"] for r in runs) >= 0.99))
    out.append(figure(f"plant process pace, {n} hulls", "x real time", [r["pace"] for r in runs],
                      [("every-step loads", [r["pace"] for r in base])]))
    return out


def bench_ingress(a) -> list[Figure]:
    from bench_ingress import measure

    r = measure(4000 if a.quick else 20000, 5000.0, a.repeat)
    return [figure("MAVLink link CPU per fuzzed datagram, screened (kernel filter + header screen)", "us",
                   r["screened"]["samples"], [(k, r[k]["samples"]) for k in ("python screen", "parsed", "floor")])]


def _import_floor() -> float:
    """Wall s of one interpreter importing the autopilot process (the floor of one start-up)."""
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-c", "import autopilot.process, zenoh"], check=True)
    return time.monotonic() - t0


LOCKSTEP_HOSTED = 10  # followers per autopilot process in the hosted lockstep20 figure


def _lockstep(a, followers: int, target_pace: float) -> list[Figure]:
    from bench_lockstep import ceiling, floor, swarm

    duration = 10.0 if a.quick else (40.0 if followers <= 2 else 20.0)  # sim s per swarm run
    runs = [swarm(followers, duration) for _ in range(a.repeat)]
    pace, start = [r[0] for r in runs], [r[1] for r in runs]
    floors = [floor(followers, int(duration * 50)) for _ in range(a.repeat)]
    ceilings = [ceiling(followers, duration) for _ in range(a.repeat)]
    out = [figure(f"lockstep pace, {followers} followers", "x real time", pace,
                  [("zenoh ping-pong (floor)", floors), ("in-process sim (ceiling)", ceilings)],
                  f">= {target_pace:.0f}x", min(pace) >= target_pace)]
    if followers == 2:
        imports = [_import_floor() for _ in range(a.repeat)]
        out.append(figure("lockstep start-up to ready", "s", start, [("one process's imports", imports)],
                          "<= 2 s", max(start) <= 2.0))
    else:  # the same swarm with its followers hosted LOCKSTEP_HOSTED to a process (autopilot/host_many.py)
        hosted = [swarm(followers, duration, LOCKSTEP_HOSTED) for _ in range(a.repeat)]
        h_pace, h_start = [r[0] for r in hosted], [r[1] for r in hosted]
        label = f"{followers} followers, --host-many {LOCKSTEP_HOSTED}"
        out.append(figure(f"lockstep pace, {label}", "x real time", h_pace,
                          [("one process each (same run)", pace), ("zenoh ping-pong (floor)", floors)],
                          f">= {target_pace:.0f}x", min(h_pace) >= target_pace))
        out.append(figure(f"lockstep start-up to ready, {label}", "s", h_start, [("one process each (same run)", start)]))
    return out


def bench_realtime(a) -> list[Figure]:
    from bench_autopilot_loop import run

    r = run(50.0, 10.0 if a.quick else 20.0)
    return [figure("real-time loop lateness, 50 Hz", "ms", r["lateness_ms"],
                   [("bare sleep loop", r["sleep_lateness_ms"])], f"0 overruns (had {r['overruns']})",
                   r["overruns"] == 0),
            figure("real-time loop compute, 50 Hz", "ms", r["compute_ms"])]


def _scale(a, followers: int, p99_target_ms: float, configs) -> list[Figure]:
    """N real-time followers at 50 Hz (usv-swarm) for 60 s, no flood, for each (loop priority,
    vessels per process[, host loop]) in ``configs``: one process per vessel at normal scheduling
    or with the loop threads at SCHED_RR 20 (rt_sched.py), or --host-many K with their ticks from
    one thread (tick_scheduler.py) or a loop thread each (--host-loop threads), in the same run."""
    from bench_flood import run_level

    seconds = 20.0 if a.quick else 60.0
    out = []
    for i, (prio, k, *how) in enumerate(configs):
        host_loop = how[0] if how else "shared"
        what = (f"{'SCHED_RR 20' if prio else 'normal scheduling'}, "
                + ("one process per vessel" if k == 1 else f"--host-many {k}, {host_loop} loop"))
        target = f"0 overruns, p99 <= {p99_target_ms:g} ms"
        try:
            r = run_level(0.0, followers, seconds, 60 + i, [], False, prio, k, host_loop)
        except RuntimeError as exc:  # e.g. 50 processes do not start on 2 cores
            out.append(figure(f"{followers} real-time followers ({what}): {exc}", "ms", [math.inf], [], target, False))
            continue
        ok = r["overruns"] == 0 and max(r["lateness_p99_ms"]) <= p99_target_ms
        out.append(figure(f"{followers} real-time followers, loop lateness p99 per follower ({what}; "
                          f"{r['overruns']} overruns, plant overruns {r['plant_overruns']}, "
                          f"{r['total_cpu_share']:.2f} cores, {r['converged']}/{followers} converged)", "ms",
                          r["lateness_p99_ms"], [], target, ok))
        out.append(figure(f"{followers} real-time followers, autopilot RSS per vessel ({what})", "MB",
                          r["follower_rss_mb"], [], "<= 60 MB", max(r["follower_rss_mb"]) <= 60.0))
    return out


BENCHES = {
    "controller": bench_controller, "loop": bench_loop, "plant": bench_plant, "publish": bench_publish,
    "sea": bench_sea, "ingress": bench_ingress,
    "lockstep": lambda a: _lockstep(a, 2, 40.0), "lockstep20": lambda a: _lockstep(a, 20, 10.0),
    "realtime": bench_realtime, "scale20": lambda a: _scale(a, 20, 1.0, ((0, 1), (20, 1), (20, 10, "threads"), (20, 10))),
    "scale50": lambda a: _scale(a, 50, 2.0, ((20, 1), (20, 25, "threads"), (20, 25))),
}
NOT_QUICK = ("lockstep20", "realtime", "scale20", "scale50")


def markdown(figs: list[Figure]) -> str:
    rows = ["| figure | unit | median | p99 | max | n | baseline (median) | target | met |",
            "|---|---|---:|---:|---:|---:|---|---|---|"]
    for f in figs:
        s = f.stats
        base = "; ".join(f"{b.name} {b.median:.4g}" for b in f.baselines) or "-"
        met = "-" if f.met is None else ("yes" if f.met else "**no**")
        rows.append(f"| {f.name} | {f.unit} | {s.median:.4g} | {s.p99:.4g} | {s.max:.4g} | {s.n} | {base} | "
                    f"{f.target or '-'} | {met} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer samples, shorter runs, the slow ones left out")
    ap.add_argument("--only", default="", help=f"comma-separated: {', '.join(BENCHES)}")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    ap.add_argument("--repeat", type=int, default=None, help="repeats of process-level figures (default 1 quick, 2)")
    a = ap.parse_args(argv)
    a.repeat = a.repeat or (1 if a.quick else 2)
    names = [n for n in a.only.split(",") if n] or [n for n in BENCHES if not (a.quick and n in NOT_QUICK)]
    unknown = [n for n in names if n not in BENCHES]
    if unknown:
        ap.error(f"unknown benchmark {', '.join(unknown)} (known: {', '.join(BENCHES)})")
    figs = []
    for n in names:
        t0 = time.monotonic()
        try:
            figs += BENCHES[n](a)
        except Exception as exc:  # noqa: BLE001 - one benchmark's failure must not lose the others' figures
            print(f"{n}: failed: {exc!r}", file=sys.stderr, flush=True)
            figs.append(figure(f"{n}: failed ({type(exc).__name__}: {str(exc)[:80]})", "-", [math.nan], met=False))
        print(f"{n}: {time.monotonic() - t0:.1f} s", file=sys.stderr, flush=True)
    print(markdown(figs))
    if a.json:
        Path(a.json).write_text(json.dumps({
            "host": {"machine": platform.machine(), "python": platform.python_version(), "quick": a.quick,
                     "time_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())},
            "figures": [f.as_json() for f in figs]}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
