"""Closed-loop scenarios in process: the same controller and hull objects the processes use,
sampled data with the command held between ticks."""

import numpy as np
import pytest

from sitl_plant.metrics import run_metrics
from sitl_plant.scenario import resolve
from sitl_plant.study.simulator import simulate

LIMIT_U_N = 2e5
LIMIT_R_NM = 1e7


@pytest.mark.parametrize("name", ["paper-line", "paper-circle"])
def test_practical_preset_converges_at_50hz_within_limits(name):
    scn = resolve(name, "practical")
    assert scn.control_rate_hz == 50.0
    assert scn.controller.tau_u_max_n == LIMIT_U_N and scn.controller.tau_r_max_nm == LIMIT_R_NM
    res = simulate(scn)
    m = run_metrics(res, scn, "practical")
    assert m["stable"], m
    for vid, v in m["vessels"].items():
        assert v["rms_distance_m"] < 0.5, (vid, v)
        assert v["settle_distance_s"] is not None and v["settle_distance_s"] < 40.0, (vid, v)
        assert v["rms_angle_rad"] < 0.05, (vid, v)
    # no command beyond the limits, ever; and the limits were actually exercised
    assert np.max(np.abs(res.tau[:, :, 0])) <= LIMIT_U_N
    assert np.max(np.abs(res.tau[:, :, 1])) <= LIMIT_R_NM
    assert np.any(np.abs(res.status["tau_r_unsat_nm"]) > LIMIT_R_NM)


def test_zero_order_hold_command_constant_between_ticks():
    """The recorded command is the one computed at the tick; the plant held it for 1/rate."""
    scn = resolve("paper-line", "practical", ["duration_s=2"])
    res = simulate(scn)
    assert len(res.t_s) == 101  # 0..2 s at 50 Hz inclusive
    np.testing.assert_allclose(np.diff(res.t_s), 0.02, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(res.tau[:, :, 0], res.status["tau_u_n"])


@pytest.mark.parametrize("nudge_m", [0.0, 1e-6])
def test_paper_preset_line_settles(nudge_m):
    """The printed law at the paper preset's rate; a 1e-6 m nudge of the start must not matter
    (at 500 Hz it does: the sgn-switched law is chaotic there, see REPORT.md section 5)."""
    base = resolve("paper-line", "paper")
    assert base.control_rate_hz == 1000.0
    sets = [f"followers.{f.vessel_id}.x_m={f.initial.x_m + nudge_m!r}" for f in base.followers]
    scn = resolve("paper-line", "paper", sets)
    res = simulate(scn)
    m = run_metrics(res, scn, "paper")
    assert m["stable"], m.get("failure")
    for v in m["vessels"].values():
        assert v["settle_distance_s"] is not None and v["settle_distance_s"] < 10.0
        assert v["rms_distance_m"] < 0.1
    # the printed law's command magnitudes are far beyond real thrusters (CONTROL_LAW.md)
    assert max(v["peak_tau_r"] for v in m["vessels"].values()) > 1e9


def test_waypoints_scenario_holds_formation_through_turns():
    scn = resolve("waypoints")
    assert scn.controller.yaw_mode.name == "CP_RATE" and scn.control_rate_hz == 50.0
    res = simulate(scn)
    m = run_metrics(res, scn, "practical")
    assert m["stable"]
    turning = np.abs(res.leader[:, 5]) > 1e-6
    assert turning.sum() > 100, "the path has turns"
    after = res.t_s > 30.0
    for i in range(len(scn.followers)):
        err = np.abs(res.status["dist_m"][:, i] - scn.followers[i].geometry.dist_m)
        assert np.max(err[after & turning]) < 0.5
        assert np.max(err[after]) < 0.5


def test_unstable_run_stops_with_reason():
    """The printed law at 50 Hz diverges: the run stops early and says why."""
    scn = resolve("paper-line", "paper", ["control.rate_hz=50", "physics.step_s=0.01"])
    res = simulate(scn)
    assert not res.stable
    assert res.failure and res.failure_time_s is not None and res.failure_time_s < scn.duration_s
    assert len(res.t_s) < int(scn.duration_s * scn.control_rate_hz)
    m = run_metrics(res, scn, "paper")
    assert m["stable"] is False and m["failure_time_s"] == res.failure_time_s


def test_finer_physics_step_agrees():
    """Practical run with a 10 ms vs 2 ms physics step: same trajectory to a few mm."""
    a = simulate(resolve("paper-line", "practical", ["duration_s=20"]))
    b = simulate(resolve("paper-line", "practical", ["duration_s=20", "physics.step_s=0.002"]))
    assert a.stable and b.stable
    err = np.max(np.abs(a.state[:, :, :2] - b.state[:, :, :2]))
    assert err < 5e-3, err


def test_sea_state_scenario_holds_formation_in_waves_wind_current():
    scn = resolve("sea-state", None, ["duration_s=60"])
    assert all(scn.environment[k]["enabled"] for k in ("waves", "wind", "current"))
    res = simulate(scn)
    m = run_metrics(res, scn, "practical")
    assert m["stable"]
    loads = res.loads[:, 0, :]
    assert np.std(loads[:, 1]) > 1e4, "waves make the sway load vary by more than the paper's disturbance"
    for v in m["vessels"].values():
        assert v["settle_distance_s"] is not None and v["rms_distance_m"] < 0.5
    assert np.max(np.abs(res.tau[:, :, 0])) <= 2e5 and np.max(np.abs(res.tau[:, :, 1])) <= 1e7
