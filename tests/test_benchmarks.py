"""The benchmark runner keeps working: a cheap benchmark through the real command line, and the
JSON it writes has every field the README promises (so the runner cannot rot unnoticed)."""

import json
import subprocess
import sys

from conftest import ROOT


def test_runner_quick_controller_writes_figures_with_baselines(tmp_path):
    out = tmp_path / "bench.json"
    p = subprocess.run([sys.executable, str(ROOT / "tests" / "benchmarks" / "run.py"), "--quick", "--only", "controller",
                        "--json", str(out)], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "| controller update, practical | us |" in p.stdout, p.stdout
    doc = json.loads(out.read_text())
    assert doc["host"]["quick"] is True
    names = [f["name"] for f in doc["figures"]]
    assert names == ["controller update, paper", "controller update, practical"]
    for f in doc["figures"]:
        assert {"name", "unit", "median", "p99", "max", "n", "baselines", "target", "met"} <= f.keys(), f
        assert 0 < f["median"] <= f["p99"] <= f["max"] and f["n"] >= 1000
        assert [b["name"] for b in f["baselines"]] == ["no-op call"]
        assert {"median", "p99", "max", "n"} <= f["baselines"][0].keys()


def test_runner_refuses_an_unknown_benchmark():
    p = subprocess.run([sys.executable, str(ROOT / "tests" / "benchmarks" / "run.py"), "--only", "nope"],
                       capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert p.returncode == 2 and "unknown benchmark nope" in p.stderr


def test_every_quick_benchmark_still_runs(tmp_path):
    """Every benchmark of ``--quick`` (all but the long real-time ones) gives its figures and none
    fails: the sea benchmark once failed unnoticed for sessions (a hand-made Namespace missing a
    new option). What it measures is not judged here (a shared CI box), only that it runs."""
    sys.path.insert(0, str(ROOT / "tests" / "benchmarks"))
    from run import BENCHES, NOT_QUICK

    out = tmp_path / "bench.json"
    p = subprocess.run([sys.executable, str(ROOT / "tests" / "benchmarks" / "run.py"), "--quick", "--json", str(out)],
                       capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-3000:]
    ran = {line.split(":")[0] for line in p.stderr.splitlines() if line.endswith(" s") and ": " in line}
    assert ran >= set(BENCHES) - set(NOT_QUICK), p.stderr[-3000:]
    figures = json.loads(out.read_text())["figures"]
    failed = [f["name"] for f in figures if "failed" in f["name"]]
    assert not failed and len(figures) >= 15, failed or len(figures)


def test_the_tick_floor_replays_the_loops_own_library_work(tmp_path):
    """The floor of the tick beyond the law (bench_loop_tick.replay_floor) does the work the
    loop's ticks did, no less: its MCAP holds exactly the messages the loop recorded in those
    ticks (topic, sim time, bytes). A floor that skipped part of the work would look cheaper
    than the libraries really are."""
    sys.path.insert(0, str(ROOT / "tests" / "benchmarks"))
    from collections import Counter

    from bench_loop_tick import measure
    from mcap.reader import make_reader

    ticks = 200
    s = measure(ticks, floor=True, log_dir=tmp_path)
    assert len(s["floor"]) == len(s["overhead"]) == ticks - ticks // 10

    def records(path):  # through the summary and its index, as Foxglove reads a file
        with open(path, "rb") as f:
            return Counter((ch.topic, m.publish_time, bytes(m.data)) for _, ch, m in make_reader(f).iter_messages())

    floor = records(tmp_path / "floor.mcap")
    first = min(t for _, t, _ in floor)
    loop = Counter({k: n for k, n in records(tmp_path / "autopilot-2.mcap").items() if k[1] >= first})
    assert floor == loop
    assert sum(floor.values()) >= 4 * len(s["floor"])  # status, cmd, state_in, target: at least
    assert 0.0 < sorted(s["floor"])[len(s["floor"]) // 2] < sorted(s["overhead"])[len(s["overhead"]) // 2]
