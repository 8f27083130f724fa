"""Batch studies on a Dask cluster (usv-sim robustness|reproduce --scheduler): a
dask.distributed LocalCluster on loopback (2 worker processes, 1 thread each, no dashboard) runs
the same plan as the local process pool, and the results are the local ones, in the same order."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import ROOT, cli
from plantproc import free_port

distributed = pytest.importorskip("distributed", reason="the dist extra (deploy/bootstrap.sh dist)")


@pytest.fixture(scope="module")
def scheduler():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address=None, scheduler_port=0)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


def _robustness(out, *args: str) -> tuple[list, str]:
    p = subprocess.run([cli("usv-sim"), "robustness", "--quick", "--cells", "nominal", "--jobs", "2",
                        "--out", str(out), *args], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads((out / "robustness.json").read_text()), p.stderr


def test_a_robustness_study_on_the_cluster_is_the_local_one(tmp_path, scheduler):
    # 8 poses: 4 batches of 8 runs (both scenarios x both laws), 2 tasks each way on --jobs 2
    local, _ = _robustness(tmp_path / "local", "--poses", "8")
    remote, err = _robustness(tmp_path / "dask", "--poses", "8", "--scheduler", scheduler)
    assert f"on the dask cluster at {scheduler}" in err and "32 runs in 4 batch(es)" in err
    assert len(remote) == len(local) == 32
    assert [r["tag"] for r in remote] == [r["tag"] for r in local]  # same order
    assert remote == local  # same metrics, to the last bit
    assert "| nominal |" in (tmp_path / "dask" / "ROBUSTNESS.md").read_text()


def test_one_run_jobs_and_the_files_they_write_come_back_from_the_workers(tmp_path, scheduler):
    from sitl_plant.study.batch_jobs import connect, run_jobs
    from sitl_plant.study.runner import Job, run_job

    short = ("duration_s=2",)
    jobs = [Job("paper-line", "practical", short, str(tmp_path / "run" / "a"), figures=False, tag={"k": 0}),
            Job("paper-circle", "practical", short, None, False, {"k": 1}),
            Job("paper-line", "practical", (*short, "followers.2.x_m=-4"), None, False, {"k": 2})]
    client = connect(scheduler)
    try:
        remote = run_jobs(jobs, 2, "one-run", engine="one-run", client=client)
    finally:
        client.close()
    local = [run_job(Job(j.scenario, j.preset, j.sets, j.out_dir and str(tmp_path / "local"), False, j.tag))
             for j in jobs]
    assert remote == local  # in job order
    for name in ("metrics.json", "scenario.json", "timeseries.npz"):  # written here, not on the worker
        assert (tmp_path / "run" / "a" / name).is_file(), name
    assert (tmp_path / "run" / "a" / "metrics.json").read_text() == (tmp_path / "local" / "metrics.json").read_text()


@pytest.mark.parametrize("address, words", [
    ("localhost:8786", "is not like tcp://HOST:8786"),
    ("tcp://127.0.0.1:99999", "is not like tcp://HOST:8786"),
    (None, "no dask scheduler answered"),  # a free port: nobody listens there
])
def test_a_bad_scheduler_is_one_line_and_exit_2(tmp_path, address, words):
    address = address or f"tcp://127.0.0.1:{free_port()}"
    for cmd in (["robustness", "--quick"], ["reproduce", "--quick"]):
        p = subprocess.run([cli("usv-sim"), *cmd, "--out", str(tmp_path), "--scheduler", address],
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, p.stderr[-2000:]
        lines = p.stderr.strip().splitlines()
        assert words in lines[-1] and "Traceback" not in p.stderr, p.stderr
        assert lines[-1].startswith(f"usv-sim {cmd[0]}: error:" if "like" in words else "usv-sim: error:")
        if "like" not in words:
            break  # the unreachable case waits for the connect timeout: once is enough


def test_dask_is_not_imported_without_scheduler():
    code = ("import sys; from sitl_plant.study import cli, batch_jobs, robustness, reproduce; "
            "cli.build_parser().parse_args(['robustness', '--out', 'x']); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stdout + p.stderr
