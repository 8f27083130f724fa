"""The sensing, link and thruster models of [impairments], measured against their configured
values (within 10 %), and the compensation pieces (lead filter, navigation filter) against
analytic responses."""

import math
from dataclasses import replace

import numpy as np
import pytest

from autopilot.control import VesselState
from autopilot.control.derivative import LeadCompensator
from autopilot.navigation import Navigator
from sitl_plant.impairments import ImpairmentError
from sitl_plant.metrics import run_metrics
from sitl_plant.physics.actuators import Thrusters
from sitl_plant.physics.radio import GilbertElliott
from sitl_plant.physics.sensing import OwnStateSensor
from sitl_plant.scenario import ScenarioError, resolve
from sitl_plant.study.simulator import simulate

IMP = resolve("paper-line").impairments
TOL = 0.10  # issue 10: measured values within 10 % of the configured ones


def _on(table, **kw):
    return replace(table, enabled=True, **kw)


def test_own_state_noise_sigma_and_latency_as_configured():
    cfg = _on(IMP.own_state, position_walk_m_sqrt_s=0.0, latency_s=0.05)
    h = 0.01
    sensor = OwnStateSensor(cfg, 1, h)
    errs = []
    x = np.zeros((1, 6))
    sensor.record(x)
    truth = [x[0].copy()]
    for k in range(1, 20001):
        x = np.array([[0.1 * k, -0.05 * k, 0.0, 1.0, 0.2, 0.01]])
        sensor.record(x)
        truth.append(x[0].copy())
        if k % 2 == 0 and k > 10:  # measured every other step, once the history is full
            meas = sensor.measure(k * h)[0]
            delayed = truth[-1 - sensor.delay_steps]
            errs.append(meas - delayed)
    e = np.array(errs)
    assert sensor.delay_steps == 5
    for j, sigma in ((0, cfg.position_sigma_m), (1, cfg.position_sigma_m), (2, cfg.heading_sigma_rad),
                     (3, cfg.velocity_sigma_ms), (4, cfg.velocity_sigma_ms), (5, cfg.yaw_rate_sigma_rads)):
        assert np.std(e[:, j]) == pytest.approx(sigma, rel=TOL), j
        assert abs(np.mean(e[:, j])) < 0.05 * sigma, "white noise has no mean (and the delay is exact)"


def test_position_bias_is_a_random_walk_of_the_configured_intensity():
    q, n, t_end, dt = 0.01, 400, 100.0, 0.5
    cfg = _on(IMP.own_state, position_sigma_m=0.0, heading_sigma_rad=0.0, yaw_rate_sigma_rads=0.0,
              velocity_sigma_ms=0.0, latency_s=0.0, position_walk_m_sqrt_s=q)
    sensor = OwnStateSensor(cfg, n, 0.5)
    sensor.record(np.zeros((n, 6)))
    for k in range(int(t_end / dt) + 1):
        bias = sensor.measure(k * dt)[:, 0]
    assert np.std(bias) == pytest.approx(q * math.sqrt(t_end), rel=TOL)


def test_sensor_draws_are_seeded_and_per_vessel():
    cfg = _on(IMP.own_state)
    a, b = OwnStateSensor(cfg, 2, 0.01), OwnStateSensor(cfg, 2, 0.01)
    for s in (a, b):
        s.record(np.zeros((2, 6)))
    ma, mb = a.measure(0.02), b.measure(0.02)
    np.testing.assert_array_equal(ma, mb)
    assert not np.allclose(ma[0], ma[1])
    np.testing.assert_array_equal(a.measure(0.02), ma), "the same instant twice: the same numbers"


def test_thruster_lag_is_first_order_with_the_configured_time_constant():
    h, T = 0.01, 0.5
    thr = Thrusters(_on(IMP.thrusters, lag_u_s=T, lag_r_s=2 * T, slew_u_n_s=0.0, slew_r_nm_s=0.0), 1, h)
    cmd = np.array([[1000.0, 2000.0]])
    out = np.array([thr.step(cmd)[0].copy() for _ in range(500)])
    t = np.arange(1, 501) * h
    np.testing.assert_allclose(out[:, 0], 1000.0 * (1 - np.exp(-t / T)), rtol=1e-12)
    # the time constant read back from the series: the first time the output passes 63.2 %
    t63 = t[np.argmax(out[:, 1] >= 2000.0 * (1 - math.exp(-1)))]
    assert t63 == pytest.approx(2 * T, rel=TOL)


def test_thruster_slew_limit_bounds_every_step():
    h = 0.01
    thr = Thrusters(_on(IMP.thrusters, lag_u_s=0.0, lag_r_s=0.0, slew_u_n_s=1e5, slew_r_nm_s=1e6), 1, h)
    out = np.array([thr.step(np.array([[2e5, -1e7]]))[0].copy() for _ in range(300)])
    d = np.abs(np.diff(np.vstack([[0.0, 0.0], out]), axis=0))
    assert d[:, 0].max() == pytest.approx(1e5 * h) and d[:, 1].max() == pytest.approx(1e6 * h)
    assert out[-1, 0] == 2e5 and out[199, 0] == pytest.approx(2e5)  # 2 s to slew 2e5 N at 1e5 N/s


@pytest.mark.parametrize("loss, burst", [(0.05, 2.0), (0.2, 3.0)])
def test_gilbert_elliott_loss_rate_and_burst_length(loss, burst):
    ch = GilbertElliott(loss, burst, seed=7)
    lost = np.array([ch.lost() for _ in range(200_000)])
    assert lost.mean() == pytest.approx(loss, rel=TOL)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], lost.astype(int), [0]])))
    runs = edges[1::2] - edges[0::2]
    assert runs.mean() == pytest.approx(burst, rel=TOL)


def test_leader_link_in_the_simulator_rate_loss_and_latency_as_configured():
    sets = ["impairments.leader_link.enabled=true", "impairments.leader_link.rate_hz=5",
            "impairments.leader_link.loss=0.2", "impairments.leader_link.latency_s=0.2", "duration_s=400"]
    scn = resolve("paper-line", "practical", sets)
    res = simulate(scn)
    sent, got = np.array(res.meta["leader_sent"]), np.array(res.meta["leader_delivered"])
    assert sent[0] == pytest.approx(5 * 400, abs=2)
    assert 1 - got / sent == pytest.approx([0.2, 0.2], rel=TOL)
    assert res.stable


def test_a_bad_impairment_field_is_a_scenario_error_naming_it():
    with pytest.raises(ScenarioError, match="impairments.leader_link.loss"):
        resolve("paper-line", None, ["impairments.leader_link.loss=1.5"])
    with pytest.raises(ScenarioError, match="impairments.own_state.enabled"):
        resolve("paper-line", None, ["impairments.own_state.enabled=1"])
    with pytest.raises(ImpairmentError, match="own_state: missing field"):
        from sitl_plant.impairments import parse

        parse({"own_state": {}})


def test_lead_filter_turns_a_lag_into_alpha_times_the_lag():
    """lag(T) after lead(T, alpha) == lag(alpha T): the thrust reaches 63 % at alpha T."""
    dt, T, alpha = 0.02, 1.0, 0.2
    lead = LeadCompensator(T, alpha)
    thr = Thrusters(_on(IMP.thrusters, lag_u_s=T, lag_r_s=T, slew_u_n_s=0.0, slew_r_nm_s=0.0), 1, dt)
    lead.update(0.0, dt)
    out = []
    for _ in range(200):
        c = lead.update(1.0, dt)
        out.append(thr.step(np.array([[c, 0.0]]))[0, 0])
    t = np.arange(1, 201) * dt
    t63 = t[np.argmax(np.array(out) >= 1 - math.exp(-1))]
    assert t63 == pytest.approx(alpha * T, abs=2 * dt)
    assert out[-1] == pytest.approx(1.0, abs=1e-3)


def test_lag_compensation_removes_the_limit_cycle_of_a_slow_thruster():
    lag = ["impairments.thrusters.enabled=true", "impairments.thrusters.lag_u_s=1.0", "impairments.thrusters.lag_r_s=1.0"]
    rms = {}
    for comp in (False, True):
        sets = lag + (["controller.act_lag_u_s=1.0", "controller.act_lag_r_s=1.0"] if comp else [])
        scn = resolve("paper-line", "practical", sets)
        m = run_metrics(simulate(scn), scn, "practical")
        rms[comp] = max(v["rms_distance_m"] for v in m["vessels"].values())
    assert rms[False] > 0.5 and rms[True] <= 0.01, rms


def test_navigation_filter_tracks_a_turn_and_smooths_heading_noise():
    dt, n = 0.02, 5000
    nav = Navigator(1.0, 2.0, 0.2, 0.1)
    rng = np.random.default_rng(3)
    sig = 0.035
    err_raw, err_est = [], []
    for k in range(n):
        t = k * dt
        r, u = 0.05, 2.0
        psi = r * t
        x, y = u / r * math.sin(psi), u / r * (1 - math.cos(psi))
        noisy = VesselState(x, y, math.remainder(psi + sig * rng.standard_normal(), 2 * math.pi), u, 0.0, r)
        est = nav.update(dt, noisy)
        if k > 500:
            err_raw.append(math.remainder(noisy.psi_rad - psi, 2 * math.pi))
            err_est.append(math.remainder(est.psi_rad - psi, 2 * math.pi))
            assert math.hypot(est.x_m - x, est.y_m - y) < 0.05
    assert np.std(err_est) < 0.1 * np.std(err_raw)
    assert abs(np.mean(err_est)) < 0.002, "no lag on a steady turn (yaw rate carried in the prediction)"


def test_gnss_cell_navigation_filter_halves_gnss_grade_position_noise():
    """The `gnss` cell's navigation filter (NAV_POS_TAU_S 4 s) against its own-state noise (1 m
    position, 0.1 m/s velocity, 0.02 rad/s yaw rate, white at 50 Hz) on a turn: the position
    estimate's error std is ~0.05 m (the 1 s default: ~0.1 m; the cell's slot error follows it)."""
    from sitl_plant.study.robustness_cells import CELLS_BY_NAME

    p = resolve("paper-circle", "practical", list(CELLS_BY_NAME["gnss"].sets)).follower_controller()
    nav = Navigator.from_params(p.replace(nav_latency_s=0.0))  # fixes on time here
    dt, n, u, r = 0.02, 6000, 2.0, 0.05
    rng = np.random.default_rng(4)
    err = []
    for k in range(n):
        psi = r * k * dt
        x, y = u / r * math.sin(psi), u / r * (1 - math.cos(psi))
        w = rng.standard_normal(6)
        est = nav.update(dt, VesselState(x + w[0], y + w[1], psi + 0.035 * w[2], u + 0.1 * w[3], 0.1 * w[4], r + 0.02 * w[5]))
        if k > 1000:
            err += [est.x_m - x, est.y_m - y]
    assert p.nav_pos_tau_s == 4.0 and np.std(err) < 0.07, np.std(err)
