"""Closed-loop scenarios in process: the same controller and hull objects the processes use,
sampled data with the command held between ticks."""

import numpy as np
import pytest

from sitl_plant.metrics import run_metrics
from sitl_plant.scenario import resolve
from sitl_plant.study.simulator import simulate

LIMIT_U_N = 2e5
LIMIT_R_NM = 1e7


# Issue 10's targets for the practical preset: RMS distance error over the last 20 s, peak speed.
RMS_TARGET_M = 0.01  # a 0.2 m bias (the printed feed-forward on the circle) fails this 20-fold
PEAK_U_MS = 3.0


@pytest.mark.parametrize("rate_hz", [20, 50, 100])
@pytest.mark.parametrize("name", ["paper-line", "paper-circle"])
def test_practical_preset_holds_the_slot_within_limits(name, rate_hz):
    step = 0.005 if rate_hz == 20 else 0.01
    scn = resolve(name, "practical", [f"control.rate_hz={rate_hz}", f"physics.step_s={step}"])
    assert scn.controller.tau_u_max_n == LIMIT_U_N and scn.controller.tau_r_max_nm == LIMIT_R_NM
    assert scn.controller.dist_ff == 0, "the disturbance is unknown to the controller"
    res = simulate(scn)
    m = run_metrics(res, scn, "practical")
    assert m["verdict"] == "converged" and not m["implausible"], m
    for vid, v in m["vessels"].items():
        assert v["rms_distance_m"] <= RMS_TARGET_M, (vid, v)
        assert v["peak_u"] <= PEAK_U_MS, (vid, v)
        assert v["settle_distance_s"] is not None and v["settle_distance_s"] < 40.0, (vid, v)
        assert v["rms_angle_rad"] < 0.01, (vid, v)
    # no command beyond the limits, ever; and the limits were actually exercised
    assert np.max(np.abs(res.tau[:, :, 0])) <= LIMIT_U_N
    assert np.max(np.abs(res.tau[:, :, 1])) <= LIMIT_R_NM
    assert np.any(np.abs(res.status["tau_r_unsat_nm"]) > LIMIT_R_NM)


def test_printed_feed_forward_leaves_a_bias_on_the_circle_and_geometry_removes_it():
    """The bias of issue 10: V_psi in the leader-velocity feed-forward leaves ~0.2 m on the circle."""
    rms = {}
    for ff in ("printed", "geometry"):
        scn = resolve("paper-circle", "practical", [f"controller.ff_mode={ff}"])
        m = run_metrics(simulate(scn), scn, "practical")
        rms[ff] = max(v["rms_distance_m"] for v in m["vessels"].values())
    assert rms["printed"] > 0.1, rms
    assert rms["geometry"] <= RMS_TARGET_M, rms


@pytest.mark.parametrize("d_m", [2.0, 4.0, 8.0])
@pytest.mark.parametrize("name", ["paper-line", "paper-circle"])
def test_one_tuning_holds_for_control_point_offsets_2_to_10_m(name, d_m):
    """k = K_PER_D d: with the old fixed k = 3 the line never settled at d = 4 m."""
    scn = resolve(name, "practical", [f"controller.cp_offset_m={d_m}"])
    assert scn.controller.k_per_d > 0
    m = run_metrics(simulate(scn), scn, "practical")
    assert m["verdict"] == "converged", m
    for v in m["vessels"].values():
        assert v["rms_distance_m"] <= RMS_TARGET_M and v["peak_u"] <= PEAK_U_MS, v


@pytest.mark.parametrize("delta", [(5.0, 30.0), (-5.0, -30.0)])
def test_slot_change_on_the_circle_recovered_without_overshoot(delta):
    """Slot moved by +-5 m and +-30 deg at 40 s on the circle: the distance error never overshoots
    the new slot by more than 1 m and is back within RMS_TARGET_M over the last 20 s."""
    import math

    from autopilot.control import Disturbance, FormationController, Geometry, VesselState
    from sitl_plant.physics.hull import hull_rhs, rk4_step

    scn = resolve("paper-circle", "practical", ["duration_s=100"])
    loads, hull, h = scn.loads(), scn.hull, scn.physics_step_s
    ctrls = [FormationController(scn.controller) for _ in scn.followers]
    x = np.array([f.initial.as_tuple() for f in scn.followers])
    tau = np.zeros((len(ctrls), 2))
    t_change, ticks = 40.0, int(scn.duration_s * scn.control_rate_hz)
    new = [Geometry(f.geometry.dist_m + delta[0], f.geometry.angle_rad + math.radians(delta[1])) for f in scn.followers]
    err = np.zeros((ticks, len(ctrls)))
    for k in range(ticks):
        t = k * scn.control_period_s
        lead = VesselState(*scn.leader_path.state(t))
        for i, c in enumerate(ctrls):
            geom = new[i] if t >= t_change else scn.followers[i].geometry
            cmd, st = c.update(scn.control_period_s, VesselState(*x[i]), lead, geom, Disturbance())
            tau[i] = cmd.tau_u_n, cmd.tau_r_nm
            err[k, i] = st.dist_m - geom.dist_m if t >= t_change else 0.0
        for j in range(scn.physics_per_tick):
            x = rk4_step(lambda tt, xs: hull_rhs(xs, tau, loads(tt, xs), hull), t + j * h, x, h)
    t_s = np.arange(ticks) * scn.control_period_s
    for i in range(len(ctrls)):
        e = err[t_s >= t_change, i]
        # overshoot: error of the opposite sign to the initial one (the new slot passed)
        sign = np.sign(e[0])
        assert np.max(-sign * e) <= 1.0, (i, np.max(-sign * e))
        assert np.sqrt(np.mean(err[t_s >= scn.duration_s - 20.0, i] ** 2)) <= RMS_TARGET_M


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
    assert m["verdict"] == "converged", m
    for v in m["vessels"].values():
        assert v["settle_distance_s"] is not None and v["settle_distance_s"] < 10.0
        assert v["rms_distance_m"] < RMS_TARGET_M
    # the printed law's command magnitudes are far beyond real thrusters (CONTROL_LAW.md): converged,
    # and flagged implausible
    assert max(v["peak_tau_r"] for v in m["vessels"].values()) > 1e9
    assert any("tau_r" in f for f in m["implausible"]), m["implausible"]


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
        assert np.max(err[after & turning]) < 0.05
        assert np.max(err[after]) < 0.05


def test_unstable_run_stops_with_reason():
    """The printed law at 50 Hz diverges (speed beyond the scenario's diverge_speed_ms, not a
    yaw-rate cut-off): the run stops early and says why."""
    scn = resolve("paper-line", "paper", ["control.rate_hz=50", "physics.step_s=0.01"])
    res = simulate(scn)
    assert not res.stable
    assert res.failure and res.failure_time_s is not None and res.failure_time_s < scn.duration_s
    assert len(res.t_s) < int(scn.duration_s * scn.control_rate_hz)
    assert res.failure == f"speed beyond {scn.verdict.diverge_speed_ms:g} m/s", res.failure
    m = run_metrics(res, scn, "paper")
    assert m["stable"] is False and m["failure_time_s"] == res.failure_time_s and m["verdict"] == "diverged"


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
        assert v["settle_distance_s"] is not None and v["rms_distance_m"] <= 0.05  # issue 10's sea-state target
    assert np.max(np.abs(res.tau[:, :, 0])) <= 2e5 and np.max(np.abs(res.tau[:, :, 1])) <= 1e7
