"""FormationController: robustness properties, input validation, and the designed sliding-surface
dynamics of the SMC channels checked against analytic solutions on the plant model (1)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from autopilot.control import (
    ControllerParams,
    Disturbance,
    FormationController,
    Geometry,
    VesselState,
)
from autopilot.control.params import DynamicLaw, VirtualLaw, YawMode
from autopilot.control.sliding_mode import (
    HullModel,
    SurgeGains,
    SwayGains,
    YawRateGains,
    surge_smc,
    sway_yaw_smc,
    yaw_rate_smc,
)
from sitl_plant.physics.environment.paper import PaperDisturbance
from sitl_plant.physics.hull import HULL_PRESETS, hull_rhs

TAU_U_MAX = 2e5
TAU_R_MAX = 1e7

COMBOS = list(itertools.product(
    [YawMode.PRINTED, YawMode.CP_RATE],
    [VirtualLaw.BIOINSPIRED, VirtualLaw.BACKSTEPPING],
    [DynamicLaw.SMC, DynamicLaw.BACKSTEPPING],
))
COMBO_IDS = [f"{y.name.lower()}-{v.name.lower()}-{d.name.lower()}" for y, v, d in COMBOS]


def vessel(pos=1e4, psi=100.0, vel=100.0, rate=10.0):
    return st.builds(
        VesselState,
        st.floats(-pos, pos), st.floats(-pos, pos), st.floats(-psi, psi),
        st.floats(-vel, vel), st.floats(-vel, vel), st.floats(-rate, rate),
    )


geometry = st.builds(Geometry, st.floats(0.0, 100.0), st.floats(-10.0, 10.0), st.floats(-10.0, 10.0),
                     st.floats(-1.0, 1.0))
disturbance = st.builds(Disturbance, st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(-1e8, 1e8))
dt_s = st.floats(1e-4, 0.5)
tick = st.tuples(dt_s, vessel(), vessel(), geometry, disturbance)

# the rest of the parameter space is drawn too
extra_params = st.fixed_dictionaries({
    "sw_fn": st.sampled_from(["sgn", "sat"]),
    "sh_disc": st.sampled_from(["exact", "euler"]),
    "kv_sign": st.sampled_from([-1, 0, 1]),
    "sw2_sign": st.sampled_from([-1, 1]),
    "vl_sign": st.sampled_from([-1, 0, 1]),
    "dist_ff": st.sampled_from([0, 1]),
    "deriv_tau_s": st.sampled_from([0.0, 0.3]),
    "cp_offset_m": st.sampled_from([0.1, 5.0, 100.0]),
    "uf_min_ms": st.sampled_from([0.01, 0.5]),
})


def make_params(yaw, virtual, dynamic, limited=True, **extra):
    lim = dict(tau_u_max_n=TAU_U_MAX, tau_r_max_nm=TAU_R_MAX) if limited else {}
    return ControllerParams(yaw_mode=yaw, virtual=virtual, dynamic=dynamic, **lim, **extra)


def check_command(cmd, status, tau_u_max=TAU_U_MAX, tau_r_max=TAU_R_MAX):
    assert math.isfinite(cmd.tau_u_n) and math.isfinite(cmd.tau_r_nm), cmd
    assert abs(cmd.tau_u_n) <= tau_u_max, cmd
    assert abs(cmd.tau_r_nm) <= tau_r_max, cmd
    assert status.tau_u_n == cmd.tau_u_n and status.tau_r_nm == cmd.tau_r_nm
    if status.fault:
        assert cmd.tau_u_n == 0.0 and cmd.tau_r_nm == 0.0


@pytest.mark.parametrize("yaw, virtual, dynamic", COMBOS, ids=COMBO_IDS)
@settings(max_examples=200, deadline=None)
@given(ticks=st.lists(tick, min_size=1, max_size=6), extra=extra_params)
def test_finite_bounded_commands(yaw, virtual, dynamic, ticks, extra):
    ctl = FormationController(make_params(yaw, virtual, dynamic, **extra))
    for dt, own, leader, geom, dist in ticks:
        cmd, status = ctl.update(dt, own, leader, geom, dist)
        check_command(cmd, status)


@pytest.mark.parametrize("yaw, virtual, dynamic", COMBOS, ids=COMBO_IDS)
@settings(max_examples=100, deadline=None)
@given(ticks=st.lists(tick, min_size=1, max_size=6))
def test_unlimited_commands_are_finite(yaw, virtual, dynamic, ticks):
    ctl = FormationController(make_params(yaw, virtual, dynamic, limited=False))
    for dt, own, leader, geom, dist in ticks:
        cmd, status = ctl.update(dt, own, leader, geom, dist)
        check_command(cmd, status, math.inf, math.inf)


EXTREME = [1e300, -1e300, 1e200, -1e150, 0.0]


@pytest.mark.parametrize("yaw, virtual, dynamic", COMBOS, ids=COMBO_IDS)
@pytest.mark.parametrize("limited", [True, False], ids=["limited", "unlimited"])
@settings(max_examples=100, deadline=None)
@given(
    own=st.builds(VesselState, *[st.sampled_from(EXTREME)] * 6),
    leader=st.builds(VesselState, *[st.sampled_from(EXTREME)] * 6),
    geom=st.builds(Geometry, *[st.sampled_from(EXTREME)] * 4),
    dist=st.builds(Disturbance, *[st.sampled_from(EXTREME)] * 3),
    dt=st.sampled_from([1e-4, 0.01, 0.5]),
)
def test_extreme_finite_inputs_fail_safe(yaw, virtual, dynamic, limited, own, leader, geom, dist, dt):
    ctl = FormationController(make_params(yaw, virtual, dynamic, limited=limited))
    lim_u, lim_r = (TAU_U_MAX, TAU_R_MAX) if limited else (math.inf, math.inf)
    cmd, status = ctl.update(dt, own, leader, geom, dist)
    check_command(cmd, status, lim_u, lim_r)
    # a normal tick afterwards still works
    cmd, status = ctl.update(0.01, VesselState(0, 0, 0, 1, 0, 0), VesselState(5, 5, 0, 2, 0, 0), Geometry(5, 1.5))
    check_command(cmd, status, lim_u, lim_r)


@pytest.mark.parametrize("yaw, virtual, dynamic", COMBOS, ids=COMBO_IDS)
def test_all_fields_1e300_gives_fault_and_zero(yaw, virtual, dynamic):
    ctl = FormationController(make_params(yaw, virtual, dynamic))
    big = VesselState(*[1e300] * 6)
    cmd, status = ctl.update(0.01, big, VesselState(*[-1e300] * 6), Geometry(1e300, 1e300, 1e300, 1e300))
    check_command(cmd, status)
    assert status.fault and (cmd.tau_u_n, cmd.tau_r_nm) == (0.0, 0.0)


MAXF = 1.7976931348623157e308


@pytest.mark.parametrize("own_psi, leader_psi, angle", [
    (MAXF, -MAXF, 0.0),  # psi_L - psi_F overflows to -inf
    (0.0, MAXF, MAXF),  # psi_L + phi_d overflows to +inf
    (-MAXF, 0.0, 0.0),
])
@pytest.mark.parametrize("yaw, virtual, dynamic", COMBOS[:2], ids=COMBO_IDS[:2])
def test_extreme_finite_headings_fail_safe(own_psi, leader_psi, angle, yaw, virtual, dynamic):
    """Finite inputs must never raise (only non-finite ones do): the command is zero with a fault."""
    ctl = FormationController(make_params(yaw, virtual, dynamic))
    cmd, status = ctl.update(0.01, VesselState(0, 0, own_psi, 1, 0, 0), VesselState(10, 0, leader_psi, 2, 0, 0),
                             Geometry(5.0, angle))
    check_command(cmd, status)


# ------------------------------------------------------------------ input validation
def _fields(cls):
    return list(cls.__slots__)


NONFINITE_CASES = (
    [("own", f) for f in _fields(VesselState)]
    + [("leader", f) for f in _fields(VesselState)]
    + [("geom", f) for f in _fields(Geometry)]
    + [("dist", f) for f in _fields(Disturbance)]
)


@pytest.mark.parametrize("label, field", NONFINITE_CASES, ids=[f"{a}.{b}" for a, b in NONFINITE_CASES])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf], ids=["nan", "inf", "-inf"])
def test_nonfinite_input_raises_naming_field(label, field, bad):
    ctl = FormationController(make_params(YawMode.PRINTED, VirtualLaw.BIOINSPIRED, DynamicLaw.SMC))
    args = {
        "own": VesselState(0.0, 0.0, 0.0, 1.0, 0.0, 0.0),
        "leader": VesselState(10.0, 5.0, 0.5, 2.0, 0.0, 0.0),
        "geom": Geometry(5.0, math.pi / 2),
        "dist": Disturbance(1.0, 2.0, 3.0),
    }
    obj = args[label]
    vals = {f: getattr(obj, f) for f in obj.__slots__}
    vals[field] = bad
    args[label] = type(obj)(**vals)
    with pytest.raises(ValueError) as exc:
        ctl.update(0.01, args["own"], args["leader"], args["geom"], args["dist"])
    assert f"{label}.{field}" in str(exc.value)
    # nothing was integrated by the rejected call
    assert (ctl.v_x, ctl.v_y, ctl.v_psi, ctl.int_surge, ctl.int_yaw) == (0.0, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf, -math.inf])
def test_bad_dt_raises(dt):
    ctl = FormationController(ControllerParams())
    with pytest.raises(ValueError, match="dt_s"):
        ctl.update(dt, VesselState(), VesselState(5, 5), Geometry(5, 0))


# ------------------------------------------------------------------ designed surface dynamics
PAPER = HULL_PRESETS["paper"]


def test_controller_default_model_is_paper_hull():
    ctl = FormationController(ControllerParams())
    assert ctl.hull == HullModel(PAPER.m11, PAPER.m22, PAPER.m33, PAPER.d11, PAPER.d22, PAPER.d33)


def _rk4(f, t, y, h):
    k1 = f(t, y)
    k2 = f(t + h / 2, y + h / 2 * k1)
    k3 = f(t + h / 2, y + h / 2 * k2)
    k4 = f(t + h, y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _surge_closed_loop(gamma_u, u0, lam1, eta1, phi1, t_end, h, loads=None):
    """Plant hull_rhs (paper) driven by surge_smc (continuous time, evaluated at every RK4 stage).

    Augmented state: [x, y, psi, u, v, r, int(e_u)]. tau_r = 0 and v = r = 0 initially, so sway
    and yaw stay at rest (with zero loads). Returns arrays t, s1, e_u.
    """
    hull = FormationController(ControllerParams()).hull

    def f(t, y):
        x = y[None, :6]
        w = np.zeros((1, 3)) if loads is None else loads(t, x)
        sm = surge_smc(hull, y[3], y[4], y[5], gamma_u, 0.0, y[6], SurgeGains(lam1, eta1, phi1, True),
                       float(w[0, 0]))
        dx = hull_rhs(x, np.array([[sm.tau_u_n, 0.0]]), w if loads is not None else np.zeros((1, 3)), PAPER)[0]
        return np.append(dx, y[3] - gamma_u)

    y = np.array([0, 0, 0, u0, 0, 0, 0.0])
    n = int(round(t_end / h))
    ts, s1, eu = [0.0], [y[3] - gamma_u + lam1 * y[6]], [y[3] - gamma_u]
    for k in range(n):
        y = _rk4(f, k * h, y, h)
        ts.append((k + 1) * h)
        s1.append(y[3] - gamma_u + lam1 * y[6])
        eu.append(y[3] - gamma_u)
        if loads is None:
            assert y[4] == 0.0 and y[5] == 0.0
    return np.array(ts), np.array(s1), np.array(eu)


@pytest.mark.parametrize("lam1", [1.0, 1.6, 0.4])
@pytest.mark.parametrize("gamma_u, u0", [(2.0, 0.0), (5.0, 7.0)])
@pytest.mark.parametrize("with_loads", [False, True], ids=["no-loads", "paper-loads-ff"])
def test_surge_smc_no_switching_exponential_decay(lam1, gamma_u, u0, with_loads):
    # eta1 = 0: ds1/dt = 0, and de_u/dt = -lam1 e_u -> e_u(t) = e_u(0) exp(-lam1 t)
    # (with the loads fed forward as d_u the result must be the same)
    loads = PaperDisturbance() if with_loads else None
    t, s1, eu = _surge_closed_loop(gamma_u, u0, lam1, 0.0, 0.1, 5.0, 0.01, loads)
    e0 = u0 - gamma_u
    np.testing.assert_allclose(s1, e0, rtol=1e-6)
    analytic = e0 * np.exp(-lam1 * t)
    np.testing.assert_allclose(eu, analytic, rtol=0.01)


@pytest.mark.parametrize("eta1, phi1, e0", [(1.2e5, 0.1, -2.0), (2.4e5, 0.5, 3.0), (150.0, 0.1, -2.0)])
def test_surge_smc_boundary_layer_reaching(eta1, phi1, e0):
    # ds1/dt = -(eta1/m11) sat(s1/phi1): linear reaching at eta1/m11 until |s1| = phi1, then
    # exponential decay at rate eta1/(m11 phi1).
    m11 = PAPER.m11
    gamma_u = 4.0
    t, s1, _ = _surge_closed_loop(gamma_u, gamma_u + e0, 1.0, eta1, phi1, 5.0, 0.005)
    slope = eta1 / m11
    t1 = (abs(e0) - phi1) / slope
    mag = np.where(t < t1, abs(e0) - slope * t, phi1 * np.exp(-(t - t1) * slope / phi1))
    analytic = math.copysign(1.0, e0) * mag
    assert np.all(np.diff(np.abs(s1)) <= 1e-12), "|s1| must decrease monotonically"
    assert np.all(np.sign(s1) == np.sign(e0)), "no overshoot through zero in the boundary layer"
    np.testing.assert_allclose(s1, analytic, rtol=0.01, atol=1e-9)


def _yaw_closed_loop(r_ref, r0, lam, eta, phi, t_end, h):
    """Plant hull_rhs (paper) with a constant surge thrust (so u, v vary) and yaw_rate_smc."""
    hull = FormationController(ControllerParams()).hull
    loads = PaperDisturbance()

    def f(t, y):
        x = y[None, :6]
        w = loads(t, x)
        yr = yaw_rate_smc(hull, y[3], y[4], y[5], r_ref, 0.0, y[6], YawRateGains(lam, eta, phi, True),
                          float(w[0, 2]))
        dx = hull_rhs(x, np.array([[6e4, yr.tau_r_nm]]), w, PAPER)[0]
        return np.append(dx, y[5] - r_ref)

    y = np.array([0, 0, 0, 2.0, 0.3, r0, 0.0])
    n = int(round(t_end / h))
    ts, sr, er = [0.0], [r0 - r_ref], [r0 - r_ref]
    for k in range(n):
        y = _rk4(f, k * h, y, h)
        ts.append((k + 1) * h)
        sr.append(y[5] - r_ref + lam * y[6])
        er.append(y[5] - r_ref)
    return np.array(ts), np.array(sr), np.array(er)


def test_yaw_rate_smc_no_switching_exponential_decay():
    t, sr, er = _yaw_closed_loop(0.1, -0.05, 1.0, 0.0, 0.02, 5.0, 0.01)
    np.testing.assert_allclose(sr, -0.15, rtol=1e-6)
    np.testing.assert_allclose(er, -0.15 * np.exp(-t), rtol=0.01)


def test_yaw_rate_smc_boundary_layer_reaching():
    # ds_r/dt = -(eta/m33) sat(s_r/phi)
    eta, phi, e0 = 636e5 * 0.05, 0.02, 0.2  # slope 0.05 rad/s^2
    t, sr, _ = _yaw_closed_loop(0.0, e0, 1.0, eta, phi, 5.0, 0.005)
    slope = eta / PAPER.m33
    t1 = (e0 - phi) / slope
    analytic = np.where(t < t1, e0 - slope * t, phi * np.exp(-(t - t1) * slope / phi))
    assert np.all(np.diff(sr) <= 1e-12)
    np.testing.assert_allclose(sr, analytic, rtol=0.01, atol=1e-9)


def _sway_closed_loop(kv_sign, sw2_sign, eta2, phi2, t_end, h, k_v=1.0, lam2=1.3):
    """Paper hull, paper loads fed forward, surge held by constant thrust; yaw torque from
    sway_yaw_smc (23)-(30). The sway reference obeys (27) exactly: Gamma_v = c0 + c1 exp(-k_v t).
    Augmented state: [x, y, psi, u, v, r, int(e_v)]. Returns t, s2, Gamma_v(t)."""
    hull = FormationController(ControllerParams()).hull
    loads = PaperDisturbance()
    c0, c1 = 0.5, 0.3
    tau_u = 7e4

    def gam(t):
        return c0 + c1 * math.exp(-k_v * t), -k_v * c1 * math.exp(-k_v * t)

    def ctrl(t, y):
        x = y[None, :6]
        w = loads(t, x)
        d_v_dot = 4e3 * 2.0 * 0.3 * math.cos(0.3 * t)  # analytic derivative of the paper's d_v
        u, v, r = y[3], y[4], y[5]
        u_dot = (hull.m22 * v * r - hull.d11 * u + tau_u + w[0, 0]) / hull.m11
        g, g_dot = gam(t)
        sw = sway_yaw_smc(hull, u, v, r, u_dot, g, g_dot, y[6],
                          SwayGains(lam2, eta2, phi2, k_v, kv_sign, sw2_sign, 0.5, True),
                          float(w[0, 1]), d_v_dot, float(w[0, 2]))
        return sw, w, g

    def f(t, y):
        sw, w, g = ctrl(t, y)
        dx = hull_rhs(y[None, :6], np.array([[tau_u, sw.tau_r_nm]]), w, PAPER)[0]
        return np.append(dx, y[4] - g)

    y = np.array([0, 0, 0, 3.0, 0.0, 0.0, 0.0])
    n = int(round(t_end / h))
    ts, s2, gv = [], [], []
    for k in range(n + 1):
        t = k * h
        sw, _, g = ctrl(t, y)
        assert y[3] > 0.5, "u stayed above the floor (the gain is exact)"
        ts.append(t)
        s2.append(sw.s2)
        gv.append(g)
        if k < n:
            y = _rk4(f, t, y, h)
    return np.array(ts), np.array(s2), np.array(gv)


def test_sway_smc_derived_signs_hold_surface():
    # kv_sign = -1 and sw2_sign = +1 are the derivation's signs (docstring): with eta2 = 0, ds2/dt = 0
    t, s2, _ = _sway_closed_loop(-1, +1, 0.0, 0.1, 3.0, 0.002)
    assert abs(s2[0]) > 1.0  # the case starts off the surface
    np.testing.assert_allclose(s2, s2[0], rtol=1e-6)


def test_sway_smc_printed_kv_sign_drifts_as_predicted():
    # kv_sign = +1 (as printed) adds 2 k_v dGamma_v to ds2/dt: s2(t) = s2(0) + 2 k_v (Gamma_v(t) - Gamma_v(0))
    t, s2, gv = _sway_closed_loop(+1, +1, 0.0, 0.1, 3.0, 0.002)
    np.testing.assert_allclose(s2, s2[0] + 2.0 * (gv - gv[0]), rtol=1e-5, atol=1e-7)
    assert abs(s2[-1] - s2[0]) > 0.1


@pytest.mark.parametrize("sw2_sign", [1, -1])
def test_sway_smc_switching_sign(sw2_sign):
    # ds2/dt = -sw2_sign eta2 sat(s2/phi2): +1 attracts to the surface, -1 (printed) repels.
    eta2, phi2 = 0.5, 0.1
    t, s2, _ = _sway_closed_loop(-1, sw2_sign, eta2, phi2, 2.0, 0.002)
    s0 = s2[0]
    assert abs(s0) > phi2 + eta2 * 2.0  # stays outside the boundary layer for the whole run
    np.testing.assert_allclose(s2, s0 - sw2_sign * eta2 * np.sign(s0) * t, rtol=1e-5, atol=1e-6)
