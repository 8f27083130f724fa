"""Environmental loads: waves (statistics, conventions, Froude-Krylov box), wind, current, factory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl_plant.physics.environment.paper import NoLoads, PaperDisturbance
from sitl_plant.physics.environment import (Current, IrregularWaves, VesselGeometry, Wind, build_loads,
                                    jonswap_spectrum)
from sitl_plant.physics.environment.waves import G_MS2, RHO_WATER_KGM3, froude_krylov_box
from sitl_plant.physics.environment.wind import GUST_BAND_HZ, HARRIS_LENGTH_M, RHO_AIR_KGM3
from sitl_plant.physics.hull import HULL_PRESETS, HullParams, hull_rhs, rk4_step

PAPER = HULL_PRESETS["paper"]
GEOM = VesselGeometry.for_paper_hull()
RNG = np.random.default_rng(12345)


def states(n, moving=True):
    x = np.zeros((n, 6))
    x[:, 0] = RNG.uniform(-500, 500, n)
    x[:, 1] = RNG.uniform(-500, 500, n)
    x[:, 2] = RNG.uniform(-4, 4, n)
    if moving:
        x[:, 3] = RNG.uniform(-1, 6, n)
        x[:, 4] = RNG.uniform(-1, 1, n)
        x[:, 5] = RNG.uniform(-0.1, 0.1, n)
    return x


def at_rest(psi_rad):
    psi = np.atleast_1d(np.asarray(psi_rad, float))
    x = np.zeros((psi.size, 6))
    x[:, 2] = psi
    return x


def integrate(x0, tau, loads, p, t_end, h):
    x = np.array(x0, dtype=float)

    def f(t, xx):
        return hull_rhs(xx, tau, loads(t, xx), p)

    for k in range(int(round(t_end / h))):
        x = rk4_step(f, k * h, x, h)
    return x


def smoothed_peak_period_s(eta, dt_s, sigma_hz=0.01):
    """Peak period of a periodogram smoothed with a Gaussian kernel (std sigma_hz)."""
    p = np.abs(np.fft.rfft(eta - eta.mean())) ** 2
    f = np.fft.rfftfreq(eta.size, dt_s)
    n = int(4 * sigma_hz / f[1])
    kern = np.exp(-0.5 * (np.arange(-n, n + 1) * f[1] / sigma_hz) ** 2)
    ps = np.convolve(p, kern / kern.sum(), "same")
    return 1.0 / f[np.argmax(ps)]


# ====================================================================== waves
def test_jonswap_is_pm_for_gamma_1_peaks_at_wp_and_carries_hs():
    hs, tp = 2.0, 8.0
    wp = 2 * math.pi / tp
    w = np.linspace(0.05, 20 * wp, 200_001)
    pm = 5 / 16 * hs**2 * wp**4 * w**-5 * np.exp(-1.25 * (wp / w) ** 4)
    np.testing.assert_allclose(jonswap_spectrum(w, hs, tp, 1.0), pm, rtol=1e-12, atol=0.0)
    for gamma in (1.0, 3.3, 7.0):
        s = jonswap_spectrum(w, hs, tp, gamma)
        assert w[np.argmax(s)] == pytest.approx(wp, rel=2e-3)
        m0 = np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(w))
        assert 4 * math.sqrt(m0) == pytest.approx(hs, rel=0.02), gamma  # approximate A_gamma
    s33 = jonswap_spectrum(wp, hs, tp, 3.3)
    assert s33 / jonswap_spectrum(wp, hs, tp, 1.0) == pytest.approx((1 - 0.287 * math.log(3.3)) * 3.3)


def test_discretisation_components():
    w = IrregularWaves(1.5, 7.0, direction_deg=40.0, n_frequencies=60, n_directions=7, seed=3)
    wp = 2 * math.pi / 7.0
    assert w.amp_m.size == 420
    assert 0.5 * np.sum(w.amp_m**2) == pytest.approx(1.5**2 / 16, rel=1e-12)
    assert np.all((w.omega_rads >= 0.3 * wp) & (w.omega_rads <= 3 * wp))
    assert np.unique(w.omega_rads).size == 420  # every component its own frequency
    rel = np.rad2deg(w.theta_rad) - 40.0
    assert np.all(np.abs(rel) < 90.0) and np.allclose(np.unique(rel), np.arange(-90 + 90 / 7, 90, 180 / 7))
    assert np.allclose(w.k_radm, w.omega_rads**2 / G_MS2)


@pytest.mark.parametrize("hs, tp, gamma", [(1.0, 6.0, 3.3), (2.5, 9.0, 1.0)])
@pytest.mark.parametrize("seed", [0, 7])
def test_hs_and_tp_recovered_from_one_hour_record(hs, tp, gamma, seed):
    dt = 0.25
    t = np.arange(0.0, 3600.0, dt)
    eta = IrregularWaves(hs, tp, gamma=gamma, direction_deg=30.0, seed=seed).elevation_m(t, 120.0, -45.0)
    assert abs(eta.mean()) < 0.05 * hs
    assert 4 * eta.std() == pytest.approx(hs, rel=0.10)
    assert smoothed_peak_period_s(eta, dt) == pytest.approx(tp, rel=0.15)


def test_same_seed_same_sea_different_seed_different_sea():
    t = np.arange(0.0, 600.0, 0.5)
    a = IrregularWaves(1.0, 6.0, seed=4).elevation_m(t, 3.0, 4.0)
    b = IrregularWaves(1.0, 6.0, seed=4).elevation_m(t, 3.0, 4.0)
    c = IrregularWaves(1.0, 6.0, seed=5).elevation_m(t, 3.0, 4.0)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c) and np.corrcoef(a, c)[0, 1] < 0.5
    x = states(5)
    assert np.array_equal(IrregularWaves(1.0, 6.0, seed=4)(12.3, x), IrregularWaves(1.0, 6.0, seed=4)(12.3, x))


def test_elevation_vectorised_over_points_and_times():
    w = IrregularWaves(1.0, 6.0, seed=1)
    xs, ys = np.linspace(-50, 50, 11), np.linspace(0, 30, 11)
    grid = w.elevation_m(17.0, xs[:, None], ys[None, :])
    assert grid.shape == (11, 11)
    assert grid[3, 4] == pytest.approx(float(w.elevation_m(17.0, xs[3], ys[4])), rel=1e-12, abs=1e-14)
    assert w.elevation_m(np.array([1.0, 2.0]), 0.0, 0.0).shape == (2,)


def test_direction_is_where_waves_travel_toward():
    # one long-crested component travelling toward east (90 deg): the crest at y_e = 0 at t arrives
    # at y_e = c dt at t + dt, with c = w / k the deep-water phase speed
    w = IrregularWaves(0.5, 8.0, direction_deg=90.0, n_frequencies=1, n_directions=1, seed=2)
    c = w.omega_rads[0] / w.k_radm[0]
    assert c == pytest.approx(G_MS2 / w.omega_rads[0])
    t, dt = 3.0, 1.7
    assert w.elevation_m(t + dt, 0.0, c * dt) == pytest.approx(w.elevation_m(t, 0.0, 0.0), abs=1e-12)
    assert w.elevation_m(t + dt, 25.0, c * dt) == pytest.approx(w.elevation_m(t, -40.0, 0.0), abs=1e-12)
    assert abs(w.elevation_m(t + dt, 0.0, -c * dt) - w.elevation_m(t, 0.0, 0.0)) > 1e-3


def test_wave_loads_are_linear_in_hs():
    x = states(6)
    t = np.arange(0.0, 300.0, 1.0)
    one = np.array([IrregularWaves(1.0, 8.0, seed=9)(tt, x) for tt in t])
    two = np.array([IrregularWaves(2.0, 8.0, seed=9)(tt, x) for tt in t])
    np.testing.assert_allclose(two, 2.0 * one, rtol=1e-12, atol=1e-9)
    rms1, rms2 = np.sqrt((one**2).mean(axis=0)), np.sqrt((two**2).mean(axis=0))
    np.testing.assert_allclose(rms2 / rms1, 2.0, rtol=1e-12)


def _rms_loads(waves, psi_rad, t_end=600.0, dt=0.5):
    x = at_rest(psi_rad)
    return np.sqrt(np.mean([waves(t, x)[0] ** 2 for t in np.arange(0.0, t_end, dt)], axis=0))


def test_head_seas_surge_beam_seas_sway():
    # waves travel toward north (0 deg): heading south (180) = head seas, heading east (90) = beam
    long_crested = IrregularWaves(1.5, 7.0, direction_deg=0.0, n_directions=1, seed=1)
    head, beam = _rms_loads(long_crested, math.pi), _rms_loads(long_crested, math.pi / 2)
    assert head[0] > 1e3 and head[1] < 1e-9 * head[0] and head[2] < 1e-9 * head[0] * GEOM.length_m
    assert beam[1] > 1e3 and beam[0] < 1e-9 * beam[1] and beam[2] < 1e-9 * beam[1] * GEOM.length_m
    quartering = _rms_loads(long_crested, math.pi * 3 / 4)
    assert quartering[2] > 1e3  # yaw ~ sin 2 beta_r, largest in quartering/bow seas
    short_crested = IrregularWaves(1.5, 7.0, direction_deg=0.0, spreading_s=1.0, seed=1)
    head, beam = _rms_loads(short_crested, math.pi), _rms_loads(short_crested, math.pi / 2)
    # cos^2 spreading: E[sin^2]/E[cos^2] = 1/3 about the mean, so ~1.7x in rms before the
    # length-wise reduction S_L of the surge force
    assert head[0] > 1.2 * head[1]
    assert beam[1] > 1.5 * beam[0]


def test_loads_depend_only_on_relative_direction():
    # rotate the sea and the hull by the same angle: same body loads at the origin
    x0, x1 = at_rest(0.3), at_rest(0.3 + math.radians(70.0))
    a = IrregularWaves(1.0, 6.0, direction_deg=10.0, seed=5)
    b = IrregularWaves(1.0, 6.0, direction_deg=80.0, seed=5)
    for t in (0.0, 5.5, 41.0):  # to float32 rounding: the kernel's products run in float32 (waves.py)
        np.testing.assert_allclose(b(t, x1), a(t, x0), rtol=1e-5, atol=0.1)


def _fk_numeric(t, x, a, w, k, th, ph, L, B, T, n=(80, 40, 40)):
    """Brute force: -grad p of the undisturbed wave integrated over the box (midpoint rule)."""
    psi = x[0, 2]
    xb = (np.arange(n[0]) + 0.5) / n[0] * L - L / 2
    yb = (np.arange(n[1]) + 0.5) / n[1] * B - B / 2
    zb = -(np.arange(n[2]) + 0.5) / n[2] * T  # z up
    X, Y, Z = np.meshgrid(xb, yb, zb, indexing="ij")
    xn = x[0, 0] + X * math.cos(psi) - Y * math.sin(psi)
    ye = x[0, 1] + X * math.sin(psi) + Y * math.cos(psi)
    phase = w * t - k * (xn * math.cos(th) + ye * math.sin(th)) + ph
    # p = rho g a e^{kz} cos(phase): grad_h p = rho g a k e^{kz} sin(phase) * (cos th, sin th)
    g = RHO_WATER_KGM3 * G_MS2 * a * k * np.exp(k * Z) * np.sin(phase)
    fx, fy = -g * math.cos(th - psi), -g * math.sin(th - psi)  # body frame
    dv = (L / n[0]) * (B / n[1]) * (T / n[2])
    return np.array([fx.sum() * dv, fy.sum() * dv, (X * fy - Y * fx).sum() * dv])


@pytest.mark.parametrize("wavelength_m", [400.0, 60.0, 20.0])
@pytest.mark.parametrize("rel_deg", [180.0, 135.0, 100.0, 30.0, -60.0])
def test_froude_krylov_closed_form_matches_pressure_integration(wavelength_m, rel_deg):
    L, B, T = 32.0, 8.0, 1.5
    k = 2 * math.pi / wavelength_m
    w = math.sqrt(G_MS2 * k)
    psi = 0.4
    th = psi + math.radians(rel_deg)
    x = np.array([[13.0, -7.0, psi, 0.0, 0.0, 0.0]])
    comp = [np.array([v]) for v in (0.8, w, k, th, 0.9)]
    closed = froude_krylov_box(2.3, x, *comp, L, B, T)[0]
    numeric = _fk_numeric(2.3, x, 0.8, w, k, th, 0.9, L, B, T)
    # midpoint rule converges at 2nd order to the closed form (checked by refining the grid);
    # components that vanish by symmetry are compared to the force (x L for yaw)
    scale = np.maximum(np.abs(numeric), np.array([1.0, 1.0, L]) * np.abs(numeric[:2]).max())
    assert np.all(np.abs(closed - numeric) < 2e-3 * scale), (closed, numeric)



def _random_fleet(n, seed):
    rng = np.random.default_rng(seed)
    x = np.zeros((n, 6))
    x[:, 0], x[:, 1] = rng.uniform(-500.0, 500.0, n), rng.uniform(-500.0, 500.0, n)
    x[:, 2] = rng.uniform(-math.pi, math.pi, n)  # headings uniform, as the prediction assumes
    return x, rng.uniform(0.0, 600.0, 30)


@pytest.mark.parametrize("sea", [dict(hs_m=1.0, tp_s=6.0, direction_deg=225.0, seed=1),  # the sea-state scenario's
                                 dict(hs_m=1.0, tp_s=4.0, seed=2, length_m=16.0, beam_m=4.0, draft_m=0.5),
                                 dict(hs_m=1.5, tp_s=7.0, direction_deg=40.0, n_directions=1, seed=3)])
def test_heading_table_within_the_error_it_predicts(sea):
    """The table's loads against the gains evaluated at every call (_fk_loads, ~1e-7): relative
    rms error per load component as HeadingTable.rms_error predicts from the second differences
    of its gains (waves.py, "Heading table"), within 20 % either way; and the prediction itself a
    hundredth of the 10 Hz sampling error (1e-3 rms) or less."""
    from sitl_plant.physics.environment.waves import _fk_loads

    waves = IrregularWaves(**sea)
    table = waves.heading_table
    x, times = _random_fleet(400, 3)
    got = np.concatenate([waves(t, x) for t in times])
    ref = np.concatenate([_fk_loads(t, x, *waves._fk) for t in times])
    rel = np.sqrt(np.mean((got - ref) ** 2, axis=0)) / np.sqrt(np.mean(ref**2, axis=0))
    assert np.all(table.rms_error < 1e-4), table.rms_error
    np.testing.assert_allclose(rel, table.rms_error, rtol=0.2)


def test_heading_table_error_falls_with_the_node_spacing_squared():
    from sitl_plant.physics.environment.waves import HeadingTable

    w = IrregularWaves(1.0, 6.0, seed=1)
    coarse, fine = (HeadingTable(w._f0, w.k_radm, w._rel_rad, 32.0, 8.0, nodes) for nodes in (256, 1024))
    np.testing.assert_allclose(coarse.rms_error / fine.rms_error, 16.0, rtol=0.05)


def test_heading_table_loads_of_a_vessel_do_not_depend_on_its_neighbours():
    """Bit for bit, alone or anywhere in blocks of any size: the batch engine relies on it."""
    waves = IrregularWaves(1.0, 6.0, direction_deg=225.0, seed=1)
    x, times = _random_fleet(130, 5)
    for t in times[:3]:
        together = waves(t, x)
        for i in (0, 1, 63, 64, 65, 129):
            assert np.array_equal(waves(t, x[i:i + 1])[0], together[i])
        assert np.array_equal(waves(t, x[60:70]), together[60:70])


def test_mixed_fleet_takes_the_gains_at_every_call():
    L = np.array([32.0, 16.0])
    waves = IrregularWaves(1.0, 6.0, seed=1, length_m=L, beam_m=np.array([8.0, 4.0]), draft_m=1.0)
    assert waves.heading_table is None
    x = states(2)
    for i in range(2):  # each row as its own one-geometry sea, to the table's error
        alone = IrregularWaves(1.0, 6.0, seed=1, length_m=float(L[i]), beam_m=float(L[i]) / 4.0, draft_m=1.0)
        np.testing.assert_allclose(waves(7.0, x)[i], alone(7.0, x[i:i + 1])[0], rtol=1e-3, atol=50.0)

def test_small_box_force_is_buoyancy_on_the_wave_slope():
    # long-wave limit: X = -rho g L B T d(eta)/d(x_b), Y = -rho g L B T d(eta)/d(y_b)
    L, B, T = 2.0, 1.0, 0.01
    waves = IrregularWaves(2.0, 9.0, direction_deg=20.0, seed=3, length_m=L, beam_m=B, draft_m=T)
    psi, xn, ye, t, d = 1.1, 40.0, -15.0, 33.0, 0.01
    fwd, stb = np.array([math.cos(psi), math.sin(psi)]), np.array([-math.sin(psi), math.cos(psi)])
    slope = [(waves.elevation_m(t, *(np.array([xn, ye]) + d * e)) - waves.elevation_m(t, *(np.array([xn, ye]) - d * e)))
             / (2 * d) for e in (fwd, stb)]
    f = waves(t, np.array([[xn, ye, psi, 0.0, 0.0, 0.0]]))[0]
    vol_w = RHO_WATER_KGM3 * G_MS2 * L * B * T
    assert f[0] == pytest.approx(-vol_w * slope[0], rel=0.01)
    assert f[1] == pytest.approx(-vol_w * slope[1], rel=0.01)


def test_wave_loads_grow_with_hull_size():
    small = IrregularWaves(1.0, 8.0, seed=2, length_m=16.0, beam_m=4.0, draft_m=0.5)
    big = IrregularWaves(1.0, 8.0, seed=2, length_m=32.0, beam_m=8.0, draft_m=1.0)
    for psi in (math.pi, math.pi / 2, 3 * math.pi / 4):
        rs, rb = _rms_loads(small, psi, 300.0), _rms_loads(big, psi, 300.0)
        dominant = np.argmax(rb[:2])
        assert rb[dominant] > 3.0 * rs[dominant]  # ~ L B T = x8 in the long-wave limit, less for short waves


# ==================================================================== current
def test_zero_current_reproduces_the_no_current_run_exactly():
    x0 = np.array([[0.0, 0.0, 0.3, 2.0, 0.1, 0.01], [5.0, -3.0, -2.0, 0.0, 0.0, 0.0]])
    tau = np.array([[3e4, 2e5], [-1e4, -1e5]])
    ref = integrate(x0, tau, NoLoads(), PAPER, 20.0, 0.05)
    for rel in (False, True):
        cur = Current(0.0, 90.0, PAPER.d11, PAPER.d22, PAPER.m11, PAPER.m22, relative_coriolis=rel)
        assert np.array_equal(integrate(x0, tau, cur, PAPER, 20.0, 0.05), ref)
        via_factory = build_loads({"current": {"speed_ms": 0.0, "relative_coriolis": rel}}, PAPER, GEOM, 2)
        assert np.array_equal(integrate(x0, tau, via_factory, PAPER, 20.0, 0.05), ref)


def test_body_frame_current_by_hand():
    cur = Current(0.5, 90.0, PAPER.d11, PAPER.d22)  # toward east
    w = cur(0.0, at_rest([0.0, math.pi / 2, math.pi]))
    np.testing.assert_allclose(w, [[0, 0.5 * PAPER.d22, 0], [0.5 * PAPER.d11, 0, 0], [0, -0.5 * PAPER.d22, 0]],
                               atol=1e-9)


@pytest.mark.parametrize("relative_coriolis", [False, True])
def test_hull_at_rest_drifts_with_the_current(relative_coriolis):
    heads = np.deg2rad([0.0, 45.0, 90.0, 160.0, 200.0, 300.0])
    x0 = at_rest(heads)
    cur = build_loads({"current": {"speed_ms": 0.5, "direction_deg": 90.0, "relative_coriolis": relative_coriolis}},
                      PAPER, GEOM, heads.size)
    t_end = 10 * max(PAPER.m11 / PAPER.d11, PAPER.m22 / PAPER.d22, PAPER.m33 / PAPER.d33)
    x = integrate(x0, np.zeros((heads.size, 2)), cur, PAPER, round(t_end, 1), 0.1)
    dx = hull_rhs(x, np.zeros((heads.size, 2)), cur(0.0, x), PAPER)
    np.testing.assert_allclose(dx[:, 0], 0.0, atol=0.005)  # 1 % of 0.5 m/s
    np.testing.assert_allclose(dx[:, 1], 0.5, atol=0.005)


def test_drifting_with_the_current_is_an_equilibrium_only_with_relative_coriolis():
    heads = np.deg2rad([0.0, 45.0, 120.0, -70.0])
    cur_abs = Current(0.5, 90.0, PAPER.d11, PAPER.d22)
    cur_rel = Current(0.5, 90.0, PAPER.d11, PAPER.d22, PAPER.m11, PAPER.m22, relative_coriolis=True)
    x = at_rest(heads)
    x[:, 3], x[:, 4] = cur_abs.body_velocity_ms(heads)
    tau = np.zeros((heads.size, 2))
    d_rel = hull_rhs(x, tau, cur_rel(0.0, x), PAPER)
    np.testing.assert_allclose(d_rel[:, 3:], 0.0, atol=1e-15)
    np.testing.assert_allclose(d_rel[:, :2], np.tile([0.0, 0.5], (heads.size, 1)), atol=1e-15)
    d_abs = hull_rhs(x, tau, cur_abs(0.0, x), PAPER)  # documented spurious Munk moment
    munk = (PAPER.m11 - PAPER.m22) * x[:, 3] * x[:, 4] / PAPER.m33
    np.testing.assert_allclose(d_abs[:, 5], munk, rtol=1e-12, atol=1e-18)
    assert abs(d_abs[1, 5]) > 1e-4


def test_relative_coriolis_is_galilean():
    # with relative_coriolis, a run in current = the no-current run carried along by the current
    x0 = np.array([[0.0, 0.0, 0.3, 2.0, 0.1, 0.01], [5.0, -3.0, -2.0, 1.0, -0.2, -0.02]])
    tau = np.array([[3e4, 2e5], [-1e4, -1e5]])
    t_end, h = 40.0, 0.02
    cur = Current(0.7, 200.0, PAPER.d11, PAPER.d22, PAPER.m11, PAPER.m22, relative_coriolis=True)
    xc0 = x0.copy()
    uc, vc = cur.body_velocity_ms(x0[:, 2])
    xc0[:, 3] += uc
    xc0[:, 4] += vc
    ref = integrate(x0, tau, NoLoads(), PAPER, t_end, h)
    got = integrate(xc0, tau, cur, PAPER, t_end, h)
    drift = 0.7 * t_end * np.array([math.cos(math.radians(200.0)), math.sin(math.radians(200.0))])
    np.testing.assert_allclose(got[:, :2], ref[:, :2] + drift, atol=1e-6)
    np.testing.assert_allclose(got[:, 2], ref[:, 2], atol=1e-9)
    uc, vc = cur.body_velocity_ms(got[:, 2])
    np.testing.assert_allclose(got[:, 3:5] - np.stack([uc, vc], 1), ref[:, 3:5], atol=1e-8)


def test_current_with_per_vessel_hulls():
    mixed = HullParams.stack([PAPER, HULL_PRESETS["do-jiang-pan"]])
    w = build_loads({"current": {"speed_ms": 1.0, "direction_deg": 0.0}}, mixed, GEOM, 2)(0.0, at_rest([0.0, 0.0]))
    np.testing.assert_allclose(w[:, 0], mixed.d11 * 1.0)
    assert w[0, 1] == w[1, 1] == 0.0


# ======================================================================= wind
def test_zero_wind_is_exactly_zero():
    x = states(50)
    assert np.array_equal(Wind(0.0, 45.0)(3.0, x), np.zeros((50, 3)))
    loads = build_loads({"wind": {"speed_ms": 0.0, "direction_deg": 123.0}}, PAPER, GEOM, 50)
    for t in (0.0, 1.0, 99.5):
        assert np.array_equal(loads(t, x), np.zeros((50, 3)))


def test_wind_load_grows_as_v_squared_at_rest():
    x = at_rest(np.linspace(-3, 3, 13))
    w5, w10 = Wind(5.0, 70.0)(0.0, x), Wind(10.0, 70.0)(0.0, x)
    np.testing.assert_allclose(w10, 4.0 * w5, rtol=1e-12, atol=1e-12)
    assert np.all(np.abs(w10).sum(axis=1) > 100.0)


def test_head_wind_by_hand_and_southward_force_from_a_northerly():
    wind = Wind(10.0, 0.0)  # from the north
    q = 0.5 * RHO_AIR_KGM3 * 100.0
    w = wind(0.0, at_rest(0.0))[0]
    np.testing.assert_allclose(w, [-q * 0.7 * GEOM.frontal_area_m2, 0.0, 0.0], atol=1e-9)
    heads = np.deg2rad([0.0, 30.0, 90.0, 180.0, 250.0])
    w = wind(0.0, at_rest(heads))
    north = w[:, 0] * np.cos(heads) - w[:, 1] * np.sin(heads)
    assert np.all(north < 0.0)
    beam = wind(0.0, at_rest(math.pi / 2))[0]  # wind on the port side pushes to starboard
    np.testing.assert_allclose(beam, [0.0, q * 0.8 * GEOM.lateral_area_m2, 0.0], atol=1e-9)


def test_wind_uses_velocity_over_ground_and_is_an_increment_over_still_air():
    # hull heading north at u in a northerly of V: X = -kx ((u + V)^2 - u^2)
    kx = 0.5 * RHO_AIR_KGM3 * 0.7 * GEOM.frontal_area_m2
    x = at_rest(0.0)
    x[0, 3] = 3.0
    np.testing.assert_allclose(Wind(10.0, 0.0)(0.0, x)[0], [-kx * (13.0**2 - 3.0**2), 0.0, 0.0], atol=1e-9)
    # tail wind equal to the hull speed: apparent wind zero, load cancels the still-air drag
    x[0, 3] = 10.0
    np.testing.assert_allclose(Wind(10.0, 180.0)(0.0, x)[0], [kx * 100.0, 0.0, 0.0], atol=1e-9)
    # yaw: wind from the starboard bow (45 deg) turns the bow to port (N < 0)
    assert Wind(10.0, 45.0)(0.0, at_rest(0.0))[0, 2] < 0.0


@pytest.mark.parametrize("seed", [0, 3])
def test_gust_statistics(seed):
    mean, std = 12.0, 2.0
    wind = Wind(mean, 30.0, gust_std_ms=std, seed=seed)
    t = np.arange(0.0, 12 * 3600.0, 1.0)
    v = wind.speed_at_ms(t)
    assert v.std() == pytest.approx(std, rel=0.15)
    assert v.mean() == pytest.approx(mean, abs=0.05 * std)
    # spectral shape: the share of variance below x = 1800 f / V = 2 follows Harris
    fc = 2.0 * mean / HARRIS_LENGTH_M
    spec = np.abs(np.fft.rfft(v - v.mean())) ** 2
    f = np.fft.rfftfreq(t.size, 1.0)
    share = spec[(f > 0) & (f < fc)].sum() / spec[f > 0].sum()
    ff = np.geomspace(*GUST_BAND_HZ, 100_001)
    s = (2.0 + (HARRIS_LENGTH_M * ff / mean) ** 2) ** (-5.0 / 6.0)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(ff))])
    assert share == pytest.approx(np.interp(fc, ff, cum) / cum[-1], rel=0.15)
    assert np.array_equal(v, Wind(mean, 30.0, gust_std_ms=std, seed=seed).speed_at_ms(t))
    assert not np.allclose(v, Wind(mean, 30.0, gust_std_ms=std, seed=seed + 1).speed_at_ms(t))


def test_gusty_load_is_the_mean_wind_load_at_the_instantaneous_speed():
    gusty = Wind(10.0, 75.0, gust_std_ms=2.0, seed=1)
    x = states(4)
    for t in (0.0, 13.0, 700.25):
        np.testing.assert_allclose(gusty(t, x), Wind(float(gusty.speed_at_ms(t)), 75.0)(t, x), rtol=1e-12)


# ==================================================================== factory
@pytest.mark.parametrize("cfg, field", [
    ({"wave": {}}, "wave"),
    ({"waves": {"hs": 1.0}}, "waves.hs"),
    ({"waves": {"hs_m": 0.0}}, "waves.hs_m"),
    ({"waves": {"hs_m": -1.0}}, "waves.hs_m"),
    ({"waves": {"hs_m": 5.0, "tp_s": 3.0}}, "waves.hs_m"),  # steeper than 1/15
    ({"waves": {"tp_s": "8"}}, "waves.tp_s"),
    ({"waves": {"gamma": 0.5}}, "waves.gamma"),
    ({"waves": {"n_directions": 7.0}}, "waves.n_directions"),
    ({"waves": {"n_frequencies": 0}}, "waves.n_frequencies"),
    ({"waves": {"seed": True}}, "waves.seed"),
    ({"waves": {"enabled": False, "bogus": 1}}, "waves.bogus"),
    ({"waves": {"enabled": 1}}, "waves.enabled"),
    ({"waves": {"direction_deg": math.nan}}, "waves.direction_deg"),
    ({"wind": {"speed_ms": -1.0}}, "wind.speed_ms"),
    ({"wind": {"speed_ms": 0.0, "gust_std_ms": 1.0}}, "wind.gust_std_ms"),
    ({"wind": {"cx": 3.0}}, "wind.cx"),
    ({"current": {"speed_ms": math.inf}}, "current.speed_ms"),
    ({"current": {"direction": 90.0}}, "current.direction"),
    ({"paper": {"amplitude_n": -4.0}}, "paper.amplitude_n"),
    ({"paper": 4000.0}, "paper"),
])
def test_bad_config_raises_naming_the_field(cfg, field):
    with pytest.raises(ValueError) as err:
        build_loads(cfg, PAPER, GEOM, 3)
    assert str(err.value).startswith(f"{field}:"), str(err.value)


def test_bad_geometry_or_vessel_count_raises():
    with pytest.raises(ValueError, match="geometry.length_m"):
        build_loads({}, PAPER, VesselGeometry(np.array([30.0, 32.0]), 8.0, 60.0, 180.0), 3)
    with pytest.raises(ValueError, match=r"hull\.m11"):
        build_loads({}, HullParams.stack([PAPER, PAPER]), GEOM, 3)
    with pytest.raises(ValueError, match="loads"):
        build_loads({}, PAPER, GEOM, 3)(0.0, states(4))


def test_empty_or_disabled_config_gives_zero_loads():
    x = states(5)
    off = {s: {"enabled": False} for s in ("paper", "waves", "wind", "current")}
    for cfg in ({}, off):
        loads = build_loads(cfg, PAPER, GEOM, 5)
        assert np.array_equal(loads(7.0, x), np.zeros((5, 3)))


def test_paper_model_reproduces_paper_disturbance_exactly():
    x = states(3)
    for amp, cfg in ((4e3, {"paper": {}}), (2.5e3, {"paper": {"amplitude_n": 2.5e3}})):
        loads, ref = build_loads(cfg, PAPER, GEOM, 3), PaperDisturbance(amp)
        for t in np.linspace(0.0, 80.0, 161):
            assert np.array_equal(loads(t, x), ref(t, x))


# every call evaluated (load_rate_hz = 0): these tests hand one loads object unrelated states
ALL_ON = {"paper": {}, "waves": {"hs_m": 2.0, "tp_s": 8.0, "direction_deg": 200.0, "seed": 1, "load_rate_hz": 0.0},
          "wind": {"speed_ms": 12.0, "direction_deg": 30.0, "gust_std_ms": 1.5, "seed": 2, "load_rate_hz": 0.0},
          "current": {"speed_ms": 0.5, "direction_deg": 90.0, "relative_coriolis": True}}


@pytest.mark.parametrize("n", [1, 7, 1000])
def test_all_models_finite_and_vectorised(n):
    x = states(n)
    loads = build_loads(ALL_ON, PAPER, GEOM, n)
    w = loads(12.5, x)
    assert w.shape == (n, 3) and np.all(np.isfinite(w))
    single = build_loads(ALL_ON, PAPER, GEOM, 1)
    for i in sorted({0, n // 2, n - 1}):
        np.testing.assert_allclose(w[i], single(12.5, x[i:i + 1])[0], rtol=1e-12, atol=1e-9)


def test_sum_of_models_and_per_vessel_geometry():
    x = states(3)
    g3 = VesselGeometry(np.array([32.0, 20.0, 40.0]), np.array([8.0, 5.0, 9.0]), np.array([60.0, 30.0, 80.0]),
                        np.array([180.0, 90.0, 250.0]), np.array([1.0, 0.7, 1.4]))
    total = build_loads(ALL_ON, PAPER, g3, 3)(5.0, x)
    parts = sum(build_loads({k: v}, PAPER, g3, 3)(5.0, x) for k, v in ALL_ON.items())
    np.testing.assert_allclose(total, parts, rtol=1e-12, atol=1e-9)
    for i in range(3):  # one-element arrays: the mixed-fleet wave kernel too (a float takes the heading table)
        gi = VesselGeometry(*(np.asarray(getattr(g3, f))[i:i + 1] for f in
                              ("length_m", "beam_m", "frontal_area_m2", "lateral_area_m2", "draft_m")))
        np.testing.assert_allclose(total[i], build_loads(ALL_ON, PAPER, gi, 1)(5.0, x[i:i + 1])[0],
                                   rtol=1e-12, atol=1e-9)


# --- loads at their own rate (physics/environment/sampling.py) ---------------------------------

def _open_loop(loads, n_steps, h=0.01):
    """Three hulls at 2 m/s in head-quartering, beam and following seas, constant thrust."""
    x = np.zeros((3, 6))
    x[:, 2] = np.radians([45.0, 135.0, 225.0])
    x[:, 3] = 2.0
    tau = np.array([[PAPER.d11 * 2.0, 0.0]] * 3)
    out, w = np.empty((n_steps, 3, 6)), np.empty((n_steps, 3, 3))
    for k in range(n_steps):
        out[k], w[k] = x, loads(k * h, x)
        x = rk4_step(lambda t, xs: hull_rhs(xs, tau, loads(t, xs), PAPER), k * h, x, h)
    return out, w


def _sea_state_waves():
    return IrregularWaves(1.0, 6.0, direction_deg=225.0, seed=1)  # the sea-state scenario's sea


def test_sampled_wave_loads_within_the_interpolation_error_the_load_spectrum_predicts():
    """Tolerance from the spectrum: linear interpolation at step dt of a sinusoid of (encounter)
    frequency w has relative rms error (w dt)^2 / sqrt(120) (sampling.py), so the sampled loads
    may differ from every-step evaluation by sqrt(sum P(w) (w dt)^4 / 120 / sum P(w)) of their
    rms, P the load's own spectrum (Hann-windowed periodogram of the every-step record). 1.3x for
    the periodogram's scatter and the second-order dead-reckoning error of the knots."""
    from sitl_plant.physics.environment import DEFAULT_LOAD_RATE_HZ, SampledLoads
    from sitl_plant.physics.environment.sampling import interpolation_rms

    h, n_steps, dt = 0.01, 6000, 1.0 / DEFAULT_LOAD_RATE_HZ
    exact = _sea_state_waves()
    traj, w_exact = _open_loop(exact, n_steps, h)
    sampled = SampledLoads(_sea_state_waves(), DEFAULT_LOAD_RATE_HZ)
    w_sampled = np.array([sampled(k * h, traj[k]) for k in range(n_steps)])
    assert sampled.evaluations <= n_steps * h * DEFAULT_LOAD_RATE_HZ + 2  # the cost: one evaluation per knot
    omega = 2 * np.pi * np.fft.rfftfreq(n_steps, h)[1:]
    for i in range(3):
        for d in range(3):
            s = w_exact[:, i, d]
            power = np.abs(np.fft.rfft((s - s.mean()) * np.hanning(n_steps)))[1:] ** 2
            predicted = interpolation_rms(power, omega, dt)
            got = np.sqrt(np.mean((w_sampled[:, i, d] - s) ** 2)) / np.std(s)
            assert predicted < 5e-3  # the default rate keeps this sea's loads within 0.5 % rms
            assert got <= 1.3 * predicted, (i, d, got, predicted)


def test_sampled_wave_loads_keep_the_trajectory_of_every_step_evaluation():
    """The trajectory error is the hull's response to the load error, which is mostly the load
    itself scaled by ~(w dt)^2 / 12 (the chord of a sinusoid): so |dx| stays within a few eps of
    the wave-induced motion |x_waves - x_calm|, eps = 3e-3 the worst relative rms load error of
    the test above; 4 eps for the peak of a record against its rms."""
    from sitl_plant.physics.environment import DEFAULT_LOAD_RATE_HZ, SampledLoads

    n_steps = 6000
    exact, _ = _open_loop(_sea_state_waves(), n_steps)
    sampled, _ = _open_loop(SampledLoads(_sea_state_waves(), DEFAULT_LOAD_RATE_HZ), n_steps)
    calm, _ = _open_loop(NoLoads(), n_steps)
    for i in range(3):
        wave_motion_m = np.max(np.hypot(*(exact[:, i, :2] - calm[:, i, :2]).T))
        err_m = np.max(np.hypot(*(sampled[:, i, :2] - exact[:, i, :2]).T))
        assert wave_motion_m > 1.0  # the waves do move the hull
        assert err_m <= 4 * 3e-3 * wave_motion_m, (i, err_m, wave_motion_m)


def test_sampled_loads_interpolate_between_knots_and_restart_when_time_jumps():
    from sitl_plant.physics.environment import SampledLoads

    class Ramp:  # w = t in every component, so interpolation is exact and the knots are visible
        calls = []

        def __call__(self, t, x):
            self.calls.append(t)
            return np.full((x.shape[0], 3), t)

    s = SampledLoads(Ramp(), 10.0)
    x = states(2)
    for t in (0.0, 0.05, 0.1, 0.105, 0.2, 0.3):
        np.testing.assert_allclose(s(t, x), t, rtol=0, atol=1e-12)
    assert Ramp.calls == pytest.approx([0.0, 0.1, 0.2, 0.3])  # one evaluation per knot
    np.testing.assert_allclose(s(7.33, x), 7.33, atol=1e-12)  # a jump: both knots of its interval
    assert Ramp.calls[-2:] == pytest.approx([7.3, 7.4])
    with pytest.raises(ValueError, match="load_rate_hz"):
        SampledLoads(Ramp(), 0.0)


@pytest.mark.parametrize("field", ["waves.load_rate_hz", "wind.load_rate_hz"])
def test_load_rate_validated(field):
    sec, key = field.split(".")
    with pytest.raises(ValueError, match=field):
        build_loads({sec: {key: -1.0}}, PAPER, GEOM, 1)
    assert build_loads({sec: {key: 0.0}}, PAPER, GEOM, 1).models[0].__class__.__name__ in ("IrregularWaves", "Wind")
