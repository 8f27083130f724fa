"""Benchmark: a real-time swarm of N followers under a flood of hostile MAVLink frames (issue 13
item 3). Not a test. For each flood level (frames/s per vessel, 0 = the baseline in the same
run) it starts ``usv-swarm -n N --duration S`` on its own instance, floods every follower's
leader port (the udpin a leader's telemetry arrives on) with fuzzed frames (tests/mavlink_fuzz.py)
from 4 sources per vessel for the whole run, and prints a Markdown table: followers converged
(the swarm summary's [verdict] rule), loop lateness p99 (median and worst over followers),
overruns, and the flood rate actually achieved by the sender.

    .venv/bin/python tests/benchmarks/bench_flood.py [--followers 10] [--seconds 60]
        [--levels 0,1000,5000] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from mavlink_fuzz import frames  # noqa: E402

SOURCES_PER_VESSEL = 4


def _flood(ports: list[int], rate_per_vessel: float, stop: threading.Event, pool: list[bytes], sent: list[int]) -> None:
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
    sent[0] = n
    for s in socks:
        s.close()


def run_level(rate: float, followers: int, seconds: float, instance: int, pool: list[bytes]) -> dict:
    with tempfile.TemporaryDirectory() as d:
        log = Path(d) / "run"
        sw = subprocess.Popen([str(ROOT / "deploy" / "sitl" / "swarm.sh"), "-n", str(followers), "-I", str(instance),
                               "--duration", str(seconds), "--log-dir", str(log)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True, start_new_session=True)
        while not sw.stdout.readline().startswith("ready"):
            if sw.poll() is not None:
                raise RuntimeError(sw.stderr.read()[-2000:])
        peer_base = 15600 + 100 * instance
        ports = [peer_base + sid for sid in range(2, 2 + followers)]
        stop, sent = threading.Event(), [0]
        t0 = time.monotonic()
        th = threading.Thread(target=_flood, args=(ports, rate, stop, pool, sent), daemon=True)
        if rate > 0:
            th.start()
        out, err = sw.communicate(timeout=seconds * 3 + 120)
        stop.set()
        if rate > 0:
            th.join(timeout=5)
        wall = time.monotonic() - t0
        m = json.loads((log / "metrics.json").read_text())
    if sw.returncode != 0:
        print(f"swarm exit {sw.returncode}:\n{err[-3000:]}", file=sys.stderr)
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit()]
    converged = sum(r[-1] == "yes" for r in rows)
    p99 = [v["lateness_p99_ms"] for v in m["loop"].values()]
    return {"flood_per_vessel_hz": rate, "achieved_per_vessel_hz": sent[0] / wall / followers if rate else 0.0,
            "followers": followers, "converged": converged, "lateness_p99_ms_median": float(np.median(p99)),
            "lateness_p99_ms_worst": float(np.max(p99)),
            "overruns": int(sum(v["overruns"] for v in m["loop"].values())), "swarm_exit": sw.returncode}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--followers", type=int, default=10)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--levels", default="0,1000,5000")
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    pool = frames(seed=7, count=4000, src_sysids=(255, 1, 3, 200), target_sysids=(0, 2, 3, 255))
    results = []
    for i, level in enumerate(float(x) for x in a.levels.split(",")):
        results.append(run_level(level, a.followers, a.seconds, 40 + i, pool))
        print(results[-1], file=sys.stderr, flush=True)
    print("| flood / vessel (asked → achieved, frames/s) | converged | lateness p99 ms (median, worst) | overruns |")
    print("|---|---|---|---|")
    for r in results:
        print(f"| {r['flood_per_vessel_hz']:.0f} → {r['achieved_per_vessel_hz']:.0f} | {r['converged']}/{r['followers']} "
              f"| {r['lateness_p99_ms_median']:.2f}, {r['lateness_p99_ms_worst']:.2f} | {r['overruns']} |")
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
