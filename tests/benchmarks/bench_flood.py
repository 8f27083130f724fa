"""Benchmark: a real-time swarm of N followers under a flood of hostile MAVLink frames (issue 13
item 3). Not a test. For each flood level (frames/s per vessel, 0 = the baseline in the same
run) it starts ``usv-swarm -n N --duration S`` on its own instance, floods every follower's
leader port (the udpin a leader's telemetry arrives on) with fuzzed frames (tests/mavlink_fuzz.py)
from 4 sources per vessel (2 sender processes) for the whole run, and prints a Markdown table: followers converged
(the swarm summary's [verdict] rule), loop lateness p99 (median and worst over followers),
overruns, and the flood rate actually achieved by the sender. The swarm is signed (--signing-key)
unless --unsigned: unsigned, fuzzed COMMAND_LONG / SET_MODE frames are obeyed (MAVLink without
signing trusts anyone) and fuzzed fixes in the leader's name hold followers in the disagreement
failsafe, so "converged" then measures the attack, not the load.

    .venv/bin/python tests/benchmarks/bench_flood.py [--followers 10] [--seconds 60]
        [--levels 0,1000,5000] [--rt-priority 0,20] [--json out.json]

``--rt-priority``: the vessels' loop threads at normal scheduling (0) or SCHED_RR (autopilot/
rt_sched.py); with several values every level runs once per value, beside each other.
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import multiprocessing as mp
import os
import re
import signal
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from mavlink_fuzz import frames  # noqa: E402

SOURCES_PER_VESSEL = 4
SENDER_PROCESSES = 4  # one Python sender tops out near 25 000 datagrams/s here: 10 vessels at 5 000/s need 2 with no margin


def _flood(ports: list[int], rate_per_vessel: float, stop, pool: list[bytes], sent) -> None:
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(SOURCES_PER_VESSEL * len(ports))]
    total_rate, t0, n = rate_per_vessel * len(ports), time.monotonic(), 0
    while not stop.is_set():
        port = ports[n % len(ports)]
        try:
            socks[n % len(socks)].sendto(pool[n % len(pool)], ("127.0.0.1", port))
        except OSError:
            pass
        n += 1
        ahead = n / total_rate - (time.monotonic() - t0)
        if ahead > 0.002:
            time.sleep(ahead)
    sent.value = n
    for s in socks:
        s.close()


def run_level(rate: float, followers: int, seconds: float, instance: int, pool: list[bytes], signed: bool,
              rt_priority: int = 0, host_many: int = 1, host_loop: str = "shared") -> dict:
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "run"
        key = Path(d) / "swarm.key"
        key.write_text("bench flood key\n")
        sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "-n", str(followers), "-I", str(instance),
                               "--duration", str(seconds), "--log-dir", str(log),
                               *(["--signing-key", str(key)] if signed else []), "--rt-priority", str(rt_priority),
                               "--host-many", str(host_many), "--host-loop", host_loop],
                              stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, start_new_session=True)
        while not sw.stdout.readline().startswith("ready"):
            if sw.poll() is not None:
                raise RuntimeError(sw.stderr.read()[-2000:])
        peer_base = 15600 + 100 * instance
        ports = [peer_base + sid for sid in range(2, 2 + followers)]
        stop = mp.Event()
        senders = [(mp.Value("q", 0), ports[i::SENDER_PROCESSES]) for i in range(SENDER_PROCESSES)]
        procs = [mp.Process(target=_flood, args=(mine, rate, stop, pool, n), daemon=True) for n, mine in senders if mine]
        t0 = time.monotonic()
        if rate > 0:
            for pr in procs:
                pr.start()
        pids = json.loads((log / "pids.json").read_text())
        pids.update({f"sender {i}": pr.pid for i, pr in enumerate(procs) if pr.pid is not None})
        cpu0, w0 = _cpu_s(pids), time.monotonic()
        time.sleep(seconds * 0.8)  # real time: the run lasts `seconds`; sample before the processes exit
        cpu1, w1 = _cpu_s(pids), time.monotonic()
        rss = _rss_mb(pids)
        try:
            out, err = sw.communicate(timeout=seconds * 3 + 120)
        except subprocess.TimeoutExpired:  # stop what it started (by its PID) before the folder goes
            sw.send_signal(signal.SIGINT)  # it stops its vessels (up to 15 s each) before it exits
            sw.communicate(timeout=15 * (followers + 3))
            stop.set()
            raise RuntimeError(f"{followers} followers: the swarm did not end within {seconds * 3 + 120:.0f} s")
        stop.set()
        if rate > 0:
            for pr in procs:
                pr.join(timeout=5)
        wall = time.monotonic() - t0
        sent = [sum(n.value for n, _ in senders)]
        m = json.loads((log / "metrics.json").read_text())
        counters = _counters(log, followers)
        plant_overruns = _plant_overruns(log / "plant.log")
    if sw.returncode != 0:
        print(f"swarm exit {sw.returncode}:\n{err[-3000:]}", file=sys.stderr)
    share = {n: (cpu1[n] - cpu0[n]) / (w1 - w0) for n in cpu0 if n in cpu1}
    foll = _per_vessel(share)
    if not_converged := [line for line in out.splitlines() if line.strip()[:1].isdigit() and line.rstrip().endswith("NO")]:
        print("not converged:\n" + "\n".join(not_converged), file=sys.stderr)
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    converged = sum(r[-1] == "yes" for r in rows)
    p99 = [v["lateness_p99_ms"] for v in m["loop"].values()]
    if not p99:  # e.g. 50 processes on 2 cores: none logged a tick with its state
        raise RuntimeError(f"{followers} followers: no follower logged a tick (swarm exit {sw.returncode})")
    return {"flood_per_vessel_hz": rate, "achieved_per_vessel_hz": sent[0] / wall / followers if rate else 0.0,
            "followers": followers, "converged": converged, "lateness_p99_ms_median": float(np.median(p99)),
            "lateness_p99_ms_worst": float(np.max(p99)), "lateness_p99_ms": p99,
            "overruns": int(sum(v["overruns"] for v in m["loop"].values())), "swarm_exit": sw.returncode,
            "signed": signed, "rt_priority": rt_priority, "follower_cpu_share_median": float(np.median(foll)) if foll else float("nan"),
            "plant_cpu_share": share.get("plant", float("nan")),
            "sender_cpu_share": sum(v for n, v in share.items() if n.startswith("sender ")),
            "total_cpu_share": sum(share.values()), "follower_counters": counters, "plant_overruns": plant_overruns,
            "follower_rss_mb": _per_vessel(rss), "host_many": host_many, "host_loop": host_loop}


def _cpu_s(pids: dict) -> dict:
    """CPU seconds (user + system) used so far by each of the swarm's processes still alive."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for name, pid in pids.items():
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[name] = (int(fields[11]) + int(fields[12])) / tick
    return out


def _rss_mb(pids: dict) -> dict:
    """Resident set size (MB) of each of the swarm's processes still alive."""
    out = {}
    for name, pid in pids.items():
        try:
            kb = next(line.split()[1] for line in Path(f"/proc/{pid}/status").read_text().splitlines()
                      if line.startswith("VmRSS:"))
        except (OSError, StopIteration):
            continue
        out[name] = int(kb) / 1024.0
    return out


def _per_vessel(rss: dict) -> list[float]:
    """Each follower's share of RSS: its process's, or a --host-many process's over its vessels."""
    out = []
    for name, mb in rss.items():
        if name.startswith("autopilot ") and name != "autopilot 1":
            out.append(mb)
        elif name.startswith("autopilots "):  # "autopilots 2-11"
            first, last = (int(x) for x in name.split()[1].split("-"))
            out += [mb / (last - first + 1)] * (last - first + 1)
    return out


def _plant_overruns(plant_log: Path) -> int | None:
    """The plant's own count of physics ticks that ran past their deadline (its last log line)."""
    found = re.findall(r"overruns (\d+)", plant_log.read_text(errors="replace")) if plant_log.exists() else []
    return int(found[-1]) if found else None


def _counters(log: Path, followers: int) -> dict:
    """Each follower's link counters (its MCAP's metadata): how the flood was dropped."""
    from gcs_tools.mcap_files import McapLog

    out = {}
    for vid in range(2, 2 + followers):
        try:
            lg = McapLog(log / f"autopilot-{vid}.mcap")
            for _ in lg.messages({"none"}):  # the metadata is read with the messages
                pass
            out[vid] = {k: int(v) for k, v in lg.metadata["counters"].items()}
        except (OSError, KeyError, ValueError) as exc:
            out[vid] = {"error": str(exc)}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--followers", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--levels", default="0,1000,5000")
    ap.add_argument("--json", default=None)
    ap.add_argument("--unsigned", action="store_true",
                    help="no --signing-key: fuzzed commands and leader fixes are then taken as they come")
    ap.add_argument("--rt-priority", default="0",
                    help="comma list of the vessels' loop-thread SCHED_RR priority (usv-swarm --rt-priority; 0: "
                         "normal scheduling); every level runs once per value, e.g. 0,20")
    a = ap.parse_args()
    pool = frames(seed=7, count=4000, src_sysids=(255, 1, 3, 200), target_sysids=(0, 2, 3, 255))
    results = []
    runs = [(float(x), int(p)) for p in a.rt_priority.split(",") for x in a.levels.split(",")]
    for i, (level, prio) in enumerate(runs):
        results.append(run_level(level, a.followers, a.seconds, 40 + i, pool, not a.unsigned, prio))
        print(results[-1], file=sys.stderr, flush=True)
    print("| loop priority | flood / vessel (asked → achieved, frames/s) | converged | lateness p99 ms (median, worst) | overruns "
          "| follower CPU (cores, median) | plant CPU (cores) | flood senders CPU (cores) | all (cores, of 2) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in results:
        prio = f"SCHED_RR {r['rt_priority']}" if r["rt_priority"] else "normal"
        print(f"| {prio} | {r['flood_per_vessel_hz']:.0f} → {r['achieved_per_vessel_hz']:.0f} | {r['converged']}/{r['followers']} "
              f"| {r['lateness_p99_ms_median']:.2f}, {r['lateness_p99_ms_worst']:.2f} | {r['overruns']} "
              f"| {r['follower_cpu_share_median']:.3f} | {r['plant_cpu_share']:.3f} | {r['sender_cpu_share']:.2f} "
              f"| {r['total_cpu_share']:.2f} |")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
