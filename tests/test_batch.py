"""The batch engine (sitl_plant/study/batch_sim.py, autopilot/control/batch.py) against the
one-run path: the same runs give the same numbers (1e-9 relative; in practice bit-equal but for
the status field dist_m, see batch_math.py), the same metrics and the same verdicts."""

import dataclasses
import math
import random

import numpy as np
import pytest

from autopilot.control import batch_math as bm
from sitl_plant.scenario import resolve
from sitl_plant.study.batch_sim import simulate_batch
from sitl_plant.study.plan import _random_pose
from sitl_plant.study.simulator import simulate

REL = 1e-9


def _close(a, b, what):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    fin = np.isfinite(a)
    assert np.array_equal(fin, np.isfinite(b)), what
    scale = np.maximum(np.abs(a[fin]), 1e-300)
    worst = float(np.max(np.abs(a[fin] - b[fin]) / scale)) if fin.any() else 0.0
    assert worst <= REL or np.allclose(a[fin], b[fin], rtol=REL, atol=1e-12), f"{what}: {worst:.3g} relative"


def _scenarios(name, preset, duration_s, n_poses=2, extra=()):
    rng = random.Random(7)
    sets = [list(_random_pose(name, rng)) for _ in range(n_poses)] + [[], ["controller.cp_offset_m=4"]]
    return [resolve(name, preset, s + [f"duration_s={duration_s}", *extra]) for s in sets]


@pytest.mark.parametrize("name", ["paper-line", "paper-circle"])
@pytest.mark.parametrize("preset, duration_s", [("practical", 25.0), ("paper", 1.0)])
def test_batch_equals_one_run_path(name, preset, duration_s):
    scns = _scenarios(name, preset, duration_s)
    batch = simulate_batch(scns, status_fields=None)
    for scn, b in zip(scns, batch):
        a = simulate(scn)
        assert (a.stable, a.failure, len(a.t_s)) == (b.stable, b.failure, len(b.t_s))
        for field in ("t_s", "leader", "state", "tau", "loads"):
            _close(getattr(a, field), getattr(b, field), field)
        for key, series in a.status.items():
            _close(series, b.status[key], f"status {key}")


def test_batch_metrics_and_verdicts_equal():
    from sitl_plant.metrics import controller_label, run_metrics

    scns = _scenarios("paper-line", "practical", 30.0, extra=["impairments.thrusters.enabled=true",
                                                               "controller.act_lag_u_s=0.5", "controller.act_lag_r_s=0.5"])
    for scn, b in zip(scns, simulate_batch(scns)):
        ma = run_metrics(simulate(scn), scn, controller_label(scn.controller))
        mb = run_metrics(b, scn, controller_label(scn.controller))
        assert (ma["verdict"], ma["stable"], ma["implausible"]) == (mb["verdict"], mb["stable"], mb["implausible"])
        for vid, va in ma["vessels"].items():
            for key, x in va.items():
                y = mb["vessels"][vid][key]
                assert (x is None) == (y is None) and (x is None or isinstance(x, bool) and x == y
                                                       or math.isclose(x, y, rel_tol=REL, abs_tol=1e-12)), key


def test_a_diverging_run_stops_where_its_one_run_simulation_stops():
    """Run 0 counts 1 m/s as diverged ([verdict] bounds are per run); run 1 is unaffected."""
    scns = [resolve("paper-line", "practical", ["duration_s=10", "verdict.diverge_speed_ms=1"]),
            resolve("paper-line", "practical", ["duration_s=10"])]
    one = [simulate(scn) for scn in scns]
    for a, b in zip(one, simulate_batch(scns, status_fields=None)):
        assert (a.stable, a.failure, a.failure_time_s, len(a.t_s)) == (b.stable, b.failure, b.failure_time_s, len(b.t_s))
        _close(a.state, b.state, "state")
    assert [a.stable for a in one] == [False, True]


def test_a_batch_refuses_runs_of_another_structure():
    with pytest.raises(ValueError, match="structure"):
        simulate_batch([resolve("paper-line", "practical"), resolve("paper-line", "practical", ["control.rate_hz=25"])])


def test_kernels_give_the_scalar_bits():
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-50, 50, 20000), [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0]])
    from autopilot.control.geometry import wrap_pi

    assert np.array_equal(bm.wrap_pi(x), [wrap_pi(v) for v in x])
    for f, g in ((np.cos, math.cos), (np.sin, math.sin), (np.exp, math.exp)):
        assert np.array_equal(f(x[:5000] / 10), [g(v / 10) for v in x[:5000]]), f.__name__
    assert np.array_equal(np.arctan2(x[:5000], x[5000:10000]), [math.atan2(a, b) for a, b in zip(x[:5000], x[5000:10000])])


def _assert_runs_equal(scns):
    for scn, b in zip(scns, simulate_batch(scns, status_fields=None)):
        a = simulate(scn)
        assert (a.stable, a.failure, len(a.t_s)) == (b.stable, b.failure, len(b.t_s))
        assert (a.meta["leader_delivered"], a.meta["leader_sent"]) == (b.meta["leader_delivered"], b.meta["leader_sent"])
        for field in ("state", "tau", "loads", "measured"):
            _close(getattr(a, field), getattr(b, field), field)
        for key, series in a.status.items():
            _close(series, b.status[key], f"status {key}")


@pytest.mark.parametrize("cell", ["rtk", "gnss"])
def test_impaired_runs_equal_the_one_run_path(cell):
    """The combined cells: own-state noise, bias and latency (+ the navigation filter for gnss),
    the leader link's rate, loss and latency, thruster lag with its lead filter, model mismatch;
    each run its own seeds."""
    from sitl_plant.study.robustness_cells import CELLS_BY_NAME

    rng = random.Random(5)
    for name in ("paper-line", "paper-circle"):
        _assert_runs_equal([resolve(name, "practical", [*CELLS_BY_NAME[cell].sets, *_random_pose(name, rng), "duration_s=12",
                                                        f"impairments.own_state.seed={100 + p}",
                                                        f"impairments.leader_link.seed={200 + p}"]) for p in range(3)])


@pytest.mark.parametrize("load_rate_hz", [10.0, 0.0])
def test_sea_loads_equal_the_one_run_path(load_rate_hz):
    """At their own rate (the knots: sampling.py) and evaluated at every RK4 stage."""
    sea = ["environment.waves.enabled=true", "environment.wind.enabled=true", "environment.wind.gust_std_ms=2.0",
           "environment.current.enabled=true", "duration_s=8", f"environment.waves.load_rate_hz={load_rate_hz}",
           f"environment.wind.load_rate_hz={load_rate_hz}"]
    rng = random.Random(9)
    _assert_runs_equal([resolve("paper-line", "practical", sea + list(_random_pose("paper-line", rng))) for _ in range(3)])


def _same_metrics(a, b, where=""):
    if isinstance(a, dict):
        assert a.keys() == b.keys() and list(a) == list(b), where
        for k in a:
            _same_metrics(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same_metrics(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and not isinstance(a, bool):
        assert math.isclose(a, b, rel_tol=REL, abs_tol=1e-12) or (math.isnan(a) and math.isnan(b)), where
    else:
        assert a == b, where


def test_a_robustness_plan_through_the_batch_engine_gives_the_one_run_metrics(capsys, tmp_path):
    """Cells lag-0.5 and own-rtk, two poses, both laws, both scenarios (batched in pairs), and a
    job that writes files (the one-run path)."""
    from sitl_plant.study import robustness
    from sitl_plant.study.batch_jobs import plan_tasks, run_jobs
    from sitl_plant.study.runner import run_job

    jobs = [dataclasses.replace(j, sets=j.sets + ("duration_s=21",))
            for j in robustness.plan(["lag-0.5", "own-rtk"], poses=2, quick=True)]
    jobs.append(dataclasses.replace(jobs[0], out_dir=str(tmp_path / "files"), figures=False))
    tasks, why = plan_tasks(jobs, workers=2, min_runs=2)
    assert sum(len(t.jobs) for t in tasks if t.batched) == 16 and why == {"writes time series and figures": 1}
    batched = run_jobs(jobs, workers=2, label="robustness", min_runs=2)
    assert "16 runs in" in capsys.readouterr().err
    for job, mb in zip(jobs, batched):
        _same_metrics(run_job(dataclasses.replace(job, out_dir=None)), mb, job.tag["cell"])


def test_leader_estimate_past_the_horizon_equals_the_one_run_path():
    """The leader link at gnss grade with a horizon (LEAD_EXTRAP_S 0.5 s) that every loss
    overruns: LEAD_FADE_S inf (dead reckoning), a finite fade and 0 (stop) in one batch."""
    from sitl_plant.study.robustness_cells import CELLS_BY_NAME

    rng = random.Random(11)
    _assert_runs_equal([resolve("paper-circle", "practical", [*CELLS_BY_NAME["link-gnss"].sets, *_random_pose("paper-circle", rng),
                                                               "duration_s=12", "controller.lead_extrap_s=0.5",
                                                               f"controller.lead_fade_s={fade}",
                                                               f"impairments.leader_link.seed={300 + p}"])
                        for p, fade in enumerate(("inf", 2.0, 0.0))])
