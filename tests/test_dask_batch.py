"""Batch studies on a Dask cluster (usv-sim robustness|reproduce --scheduler): a
dask.distributed LocalCluster on loopback (2 worker processes, 1 thread each, no dashboard) runs
the same plan as the local process pool, and the results are the local ones, in the same order."""

from __future__ import annotations

import json
import subprocess
import sys
import time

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
    from sitl_plant.study.batch_jobs import run_jobs
    from sitl_plant.study.cluster import connect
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


@pytest.mark.parametrize("address", ["localhost:8786", "tcp://127.0.0.1:99999", "tcp://a b:1", "http://h:8786"])
def test_a_malformed_scheduler_address_is_argparse_one_line_and_exit_2(address, capsys):
    from sitl_plant.study.cli import build_parser

    for cmd in ("robustness", "reproduce"):
        with pytest.raises(SystemExit) as exc:
            build_parser().parse_args([cmd, "--out", "x", "--scheduler", address])
        err = capsys.readouterr().err.strip()
        assert exc.value.code == 2 and len(err.splitlines()) == 1, err
        assert err.startswith(f"usv-sim {cmd}: error: argument --scheduler") and "is not like tcp://HOST:8786" in err


def test_a_scheduler_nobody_answers_is_one_line_and_exit_2(tmp_path):
    address = f"tcp://127.0.0.1:{free_port()}"  # nobody listens there
    for cmd in ("robustness", "reproduce"):
        t0 = time.monotonic()
        p = subprocess.run([cli("usv-sim"), cmd, "--quick", "--out", str(tmp_path), "--scheduler", address],
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
        assert p.stderr.strip().splitlines()[-1] == f"usv-sim: error: --scheduler {address}: cannot connect " \
                                                      "(Connection refused)", p.stderr
        assert time.monotonic() - t0 < 15, "said at once, not after the client's retries"


def test_dask_is_not_imported_without_scheduler():
    code = ("import sys; from sitl_plant.study import cli, batch_jobs, cluster, robustness, reproduce; "
            "cli.build_parser().parse_args(['robustness', '--out', 'x']); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert p.returncode == 0 and p.stdout.strip() == "[]", p.stdout + p.stderr
