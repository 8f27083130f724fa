"""FormationController.update gives the bits of the plain composition of the law's public pure
functions (formation_errors, shunting_step, bioinspired/backstepping_velocity, DirtyDerivative,
surge_smc, sway_yaw_smc, yaw_rate_smc, backstepping_*, integrate_conditionally, LeadCompensator,
clamp), written out here as ``Reference``: for every law variant, over random sequences of
states, through the fault path and across ``with_params``. One ulp of difference fails."""

from __future__ import annotations

import itertools
import math
import struct

import numpy as np
import pytest

from autopilot.control import (
    ControllerParams,
    ControllerStatus,
    Disturbance,
    FormationController,
    Geometry,
    VesselState,
    formation_errors,
)
from autopilot.control.backstepping import backstepping_surge, backstepping_yaw
from autopilot.control.controller import NO_DISTURBANCE, Command
from autopilot.control.derivative import DirtyDerivative, LeadCompensator
from autopilot.control.limits import clamp, integrate_conditionally
from autopilot.control.params import DynamicLaw, FeedForward, ShuntDisc, SwitchFn, VirtualLaw, YawMode
from autopilot.control.shunting import shunting_step
from autopilot.control.sliding_mode import (
    HullModel,
    SurgeGains,
    SwayGains,
    YawRateGains,
    surge_smc,
    sway_yaw_smc,
    yaw_rate_smc,
)
from autopilot.control.virtual_velocity import backstepping_velocity, bioinspired_velocity


class Reference:
    """The cascade as a straight composition of the public functions (the controller as it was
    before its update was flattened for speed)."""

    def __init__(self, p: ControllerParams) -> None:
        self.params = p
        self.hull = HullModel(p.mdl_m11, p.mdl_m22, p.mdl_m33, p.mdl_d11, p.mdl_d22, p.mdl_d33)
        bl = p.sw_fn == SwitchFn.SAT
        self.surge_g = SurgeGains(p.smc_lam1, p.smc_eta1, p.smc_phi1, bl)
        self.sway_g = SwayGains(p.smc_lam2, p.smc_eta2, p.smc_phi2, p.smc_kv, p.kv_sign, p.sw2_sign, p.uf_min_ms, bl)
        self.yr_g = YawRateGains(p.yr_lam, p.yr_eta, p.yr_phi, bl)
        self.d_gu, self.d_gv, self.d_gr = (DirtyDerivative(p.deriv_tau_s) for _ in range(3))
        self.d_dv = DirtyDerivative(0.0)
        self.lead_u = LeadCompensator(p.act_lag_u_s, p.act_lead_alpha)
        self.lead_r = LeadCompensator(p.act_lag_r_s, p.act_lead_alpha)
        self.reset()

    def filters(self):
        return (self.d_gu, self.d_gv, self.d_gr, self.d_dv, self.lead_u, self.lead_r)

    def with_params(self, p: ControllerParams) -> "Reference":
        new = Reference(p)
        new.v_x, new.v_y, new.v_psi, new.int_surge, new.int_yaw = self.v_x, self.v_y, self.v_psi, self.int_surge, self.int_yaw
        for a, b in zip(self.filters()[:4], new.filters()[:4]):
            b._z, b._primed = a._z, a._primed
        for a, b in zip(self.filters()[4:], new.filters()[4:]):
            b._x, b._y, b._primed = a._x, a._y, a._primed
        return new

    def reset(self) -> None:
        self.v_x = self.v_y = self.v_psi = self.int_surge = self.int_yaw = 0.0
        for f in self.filters():
            f.reset()

    def update(self, dt, own, leader, geom, dist=NO_DISTURBANCE):
        if not (math.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt!r}")
        for label, obj in (("own", own), ("leader", leader), ("geom", geom), ("dist", dist)):
            for f in obj.__slots__:
                if not math.isfinite(getattr(obj, f)):
                    raise ValueError(f"{label}.{f} is not finite: {getattr(obj, f)!r}")
        try:
            out = self._update(dt, own, leader, geom, dist)
        except (OverflowError, ZeroDivisionError, ValueError):
            out = None
        if out is None:
            self.reset()
            return Command(0.0, 0.0), ControllerStatus(*([math.nan] * 20), 0.0, 0.0, False, False, True)
        return out

    def _update(self, dt, own, leader, geom, dist):
        p, hull = self.params, self.hull
        u, v, r = own.u_ms, own.v_ms, own.r_rads
        d = p.cp_offset_m
        err = formation_errors(own, leader, geom, d)
        if p.virtual == VirtualLaw.BIOINSPIRED:
            vx = shunting_step(self.v_x, err.e_x_m, p.sh_a1, p.sh_b1, p.sh_d1, dt, p.sh_disc)
            vy = shunting_step(self.v_y, err.e_y_m, p.sh_a2, p.sh_b2, p.sh_d2, dt, p.sh_disc)
            vp = shunting_step(self.v_psi, err.e_psi_rad, p.sh_a3, p.sh_b3, p.sh_d3, dt, p.sh_disc)
            k = p.k_per_d * d if p.k_per_d > 0.0 else p.k
            ff = err.e_psi_rad if p.ff_mode == FeedForward.GEOMETRY else None
            g_u, g_v, g_r = bioinspired_velocity(err, vx, vy, vp, leader, r, geom, d, k, p.k3, p.vl_sign, ff)
        else:
            vx, vy, vp = err.e_x_m, err.e_y_m, err.e_psi_rad
            g_u, g_v, g_r = backstepping_velocity(err, leader, r, geom, d, p.k1, p.k2, p.k3, p.vl_sign)
        g_u = min(max(g_u, p.u_ref_min_ms), p.u_ref_max_ms)
        g_u_dot, g_v_dot = self.d_gu.update(g_u, dt), self.d_gv.update(g_v, dt)
        if p.dist_ff:
            d_u, d_v, d_r = dist.du_n, dist.dv_n, dist.dr_nm
            d_v_dot = self.d_dv.update(d_v, dt)
        else:
            d_u = d_v = d_r = d_v_dot = 0.0
        # surge
        int_u = self.int_surge
        if p.dynamic == DynamicLaw.SMC:
            inc_u = (u - g_u) * dt
            sm = surge_smc(hull, u, v, r, g_u, g_u_dot, self.int_surge + inc_u, self.surge_g, d_u)
            tau_u_unsat, s_surge = sm.tau_u_n, sm.s1
            int_u = integrate_conditionally(self.int_surge, inc_u, -1.0, tau_u_unsat, p.tau_u_max_n)
        else:
            tau_u_unsat, s_surge = backstepping_surge(hull, u, v, r, g_u, g_u_dot, p.bs_k6), math.nan
        tau_u_unsat = self.lead_u.update(tau_u_unsat, dt)
        tau_u = clamp(tau_u_unsat, p.tau_u_max_n)
        # yaw
        r_ref = clamp(r + (g_v - v) / d, p.yr_max) if p.yaw_mode == YawMode.CP_RATE else g_r
        r_ref_dot = self.d_gr.update(r_ref, dt)
        int_r = self.int_yaw
        if p.dynamic == DynamicLaw.SMC and p.yaw_mode == YawMode.PRINTED:
            u_dot = (hull.m22 * v * r - hull.d11 * u + tau_u + d_u) / hull.m11
            inc_r = (v - g_v) * dt
            sw = sway_yaw_smc(hull, u, v, r, u_dot, g_v, g_v_dot, self.int_yaw + inc_r, self.sway_g, d_v, d_v_dot, d_r)
            tau_r_unsat, s_yaw = sw.tau_r_nm, sw.s2
            int_r = integrate_conditionally(self.int_yaw, inc_r, float(p.sw2_sign), tau_r_unsat, p.tau_r_max_nm)
        elif p.dynamic == DynamicLaw.SMC:
            inc_r = (r - r_ref) * dt
            yr = yaw_rate_smc(hull, u, v, r, r_ref, r_ref_dot, self.int_yaw + inc_r, self.yr_g, d_r)
            tau_r_unsat, s_yaw = yr.tau_r_nm, yr.s_r
            int_r = integrate_conditionally(self.int_yaw, inc_r, -1.0, tau_r_unsat, p.tau_r_max_nm)
        else:
            tau_r_unsat, s_yaw = backstepping_yaw(hull, u, v, r, r_ref, r_ref_dot, p.bs_k7), math.nan
        tau_r_unsat = self.lead_r.update(tau_r_unsat, dt)
        tau_r = clamp(tau_r_unsat, p.tau_r_max_nm)
        if not all(map(math.isfinite, (tau_u, tau_r, vx, vy, vp, int_u, int_r))):
            return None
        self.v_x, self.v_y, self.v_psi, self.int_surge, self.int_yaw = vx, vy, vp, int_u, int_r
        status = ControllerStatus(
            err.e_x_m, err.e_y_m, err.e_psi_rad, err.dist_m, err.angle_rad, vx, vy, vp, g_u, g_v, g_r,
            g_u_dot, g_v_dot, r_ref, s_surge, s_yaw, int_u, int_r, tau_u_unsat, tau_r_unsat, tau_u, tau_r,
            tau_u != tau_u_unsat, tau_r != tau_r_unsat, False,
        )
        return Command(tau_u, tau_r), status


def bits(values) -> list:
    """Every float by its 64 bits (so -0.0 != 0.0 and one ulp shows); other values as they are."""
    return [struct.pack("<d", x) if isinstance(x, float) else (type(x), x) for x in values]


def assert_same(ctl: FormationController, ref: Reference, out, ref_out, where) -> None:
    (cmd, st), (rcmd, rst) = out, ref_out
    assert type(cmd) is Command and type(st) is ControllerStatus, where
    assert bits((cmd.tau_u_n, cmd.tau_r_nm)) == bits((rcmd.tau_u_n, rcmd.tau_r_nm)), where
    for name, a, b in zip(ControllerStatus._fields, st, rst):
        assert bits([a]) == bits([b]), (where, name, a, b)
    state = ("v_x", "v_y", "v_psi", "int_surge", "int_yaw")
    assert bits(getattr(ctl, n) for n in state) == bits(getattr(ref, n) for n in state), where


# Every option row, and the presets' shapes (limits, reference clamps, k_per_d, lead filters).
VARIANTS = list(itertools.product(VirtualLaw, DynamicLaw, YawMode, FeedForward, SwitchFn, ShuntDisc, (0, 1), (False, True)))
VARIANT_IDS = ["-".join(str(int(x)) for x in v) for v in VARIANTS]


def params_for(variant, rng) -> ControllerParams:
    virtual, dynamic, yaw, ff, sw, disc, dist_ff, lead = variant
    limited = rng.random() < 0.7
    return ControllerParams(
        virtual=virtual, dynamic=dynamic, yaw_mode=yaw, ff_mode=ff, sw_fn=sw, sh_disc=disc, dist_ff=dist_ff,
        act_lag_u_s=float(rng.choice([0.5, 2.0])) if lead else 0.0,
        act_lag_r_s=float(rng.choice([0.0, 1.0, 3.0])) if lead else 0.0,
        act_lead_alpha=float(rng.uniform(0.05, 1.0)),
        vl_sign=int(rng.integers(-1, 2)), kv_sign=int(rng.integers(-1, 2)), sw2_sign=int(rng.choice([-1, 1])),
        cp_offset_m=float(rng.choice([0.1, 5.0, 10.0, 100.0])),
        k_per_d=float(rng.choice([0.0, 0.15])), k=float(rng.uniform(0, 5)), k1=float(rng.uniform(0, 5)),
        k2=float(rng.uniform(0, 5)), k3=float(rng.uniform(0, 5)),
        sh_a1=float(rng.choice([0.0, 4.0])), sh_a2=float(rng.uniform(0, 10)), sh_a3=float(rng.uniform(0, 10)),
        sh_b1=float(rng.uniform(0, 10)), sh_d2=float(rng.uniform(0, 10)),
        u_ref_max_ms=float(rng.choice([math.inf, 2.9])), u_ref_min_ms=float(rng.choice([-math.inf, 0.0])),
        deriv_tau_s=float(rng.choice([0.0, 0.1, 0.3])),
        smc_lam1=float(rng.uniform(0, 3)), smc_eta1=float(rng.choice([150.0, 2e4])), smc_phi1=float(rng.uniform(0.01, 1)),
        smc_lam2=float(rng.uniform(0, 3)), smc_eta2=float(rng.uniform(0, 500)), smc_kv=float(rng.uniform(0, 2)),
        uf_min_ms=float(rng.choice([0.01, 0.5])), bs_k6=float(rng.uniform(0, 3)), bs_k7=float(rng.uniform(0, 3)),
        yr_max=float(rng.choice([0.3, 0.5])), yr_lam=float(rng.uniform(0, 3)), yr_eta=float(rng.choice([2e6, 1e3])),
        tau_u_max_n=2e5 if limited else math.inf, tau_r_max_nm=1e7 if limited else math.inf,
    )


def random_tick(rng, k):
    """A state near the slot (so the limits, boundary layers and switching signs all change), now
    and then far off, exactly zero or at an extreme finite value (the fault path)."""
    def f(scale):
        x = rng.normal(0.0, scale)
        c = rng.random()
        return 0.0 if c < 0.03 else (-0.0 if c < 0.04 else (float(rng.choice([1e300, -1e300])) if c < 0.045 else x))
    spread = 10.0 if rng.random() < 0.2 else 1.0
    dt = float(rng.choice([0.001, 0.02, 0.1]))
    own = VesselState(-4.0 + f(spread), 2.0 * k * dt + f(spread), 1.57 + f(0.1 * spread), 2.0 + f(0.5 * spread),
                      f(0.1 * spread), f(0.02 * spread))
    leader = VesselState(f(0.1), 2.0 * k * dt, 1.5708 + f(0.05), 2.0 + f(0.1), f(0.05), f(0.02))
    geom = Geometry(5.0 + f(0.5), 1.5708 + f(0.1), f(0.1), f(0.01))
    dist = Disturbance(f(1e4), f(1e4), f(1e6)) if rng.random() < 0.8 else NO_DISTURBANCE
    return dt, own, leader, geom, dist


@pytest.mark.parametrize("variant", VARIANTS, ids=VARIANT_IDS)
def test_update_gives_the_reference_bits(variant):
    rng = np.random.default_rng(VARIANTS.index(variant))
    faults = 0
    for run in range(3):
        p = params_for(variant, rng)
        ctl, ref = FormationController(p), Reference(p)
        for k in range(40):
            tick = random_tick(rng, k)
            out, ref_out = ctl.update(*tick), ref.update(*tick)
            assert_same(ctl, ref, out, ref_out, (run, k, tick))
            faults += out[1].fault
            if k == 20:  # a gain change in flight, to another variant: the filter states carry over
                q = params_for(VARIANTS[int(rng.integers(len(VARIANTS)))], rng)
                ctl, ref = ctl.with_params(q), ref.with_params(q)
    assert faults < 3 * 40


@pytest.mark.parametrize("preset", ["paper", "practical"])
def test_presets_give_the_reference_bits_on_a_run(preset):
    from sitl_plant.scenario import resolve

    scn = resolve("paper-line", preset)
    ctl, ref = FormationController(scn.controller), Reference(scn.controller)
    rng = np.random.default_rng(7)
    dt = scn.control_period_s
    for k in range(500):
        own = VesselState(-4.0 + rng.normal(0, 0.5), 2.0 * k * dt + rng.normal(0, 0.5), 1.57 + rng.normal(0, 0.05),
                          2.0 + rng.normal(0, 0.1), rng.normal(0, 0.1), rng.normal(0, 0.02))
        leader = VesselState(0.0, 2.0 * k * dt, 1.5708, 2.0, 0.0, 0.0)
        dist = Disturbance(rng.normal(0, 1e4), rng.normal(0, 1e4), rng.normal(0, 1e6))
        tick = (dt, own, leader, Geometry(5.0, 1.5708), dist)
        assert_same(ctl, ref, ctl.update(*tick), ref.update(*tick), k)


def test_extreme_finite_inputs_fault_like_the_reference():
    p = ControllerParams(tau_u_max_n=2e5, tau_r_max_nm=1e7)
    ctl, ref = FormationController(p), Reference(p)
    ok = (0.01, VesselState(0, 0, 0, 1, 0, 0), VesselState(5, 5, 0, 2, 0, 0), Geometry(5, 1.5))
    for bad in [(0.01, VesselState(*[1e300] * 6), VesselState(*[-1e300] * 6), Geometry(1e300, 1e300, 1e300, 1e300)),
                (0.01, VesselState(0, 0, 1.7976931348623157e308, 1, 0, 0), VesselState(10, 0, -1.7976931348623157e308),
                 Geometry(5.0, 0.0)),
                (1e-4, VesselState(1e200, -1e150), VesselState(-1e300, 1e300, 0, 1e300), Geometry(5.0, 1.0))]:
        for tick in (ok, ok, bad, ok, ok):
            out = ctl.update(*tick)
            assert_same(ctl, ref, out, ref.update(*tick), tick)
        assert out[1].fault is False


@pytest.mark.parametrize("which", range(19))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_inputs_raise_the_reference_message(which, bad):
    vals = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 10.0, 5.0, 0.5, 2.0, 0.0, 0.0, 5.0, math.pi / 2, 0.0, 0.0, 1.0, 2.0, 3.0]
    vals[which] = bad
    if which < 18:
        vals[which + 1] = -bad  # a second non-finite field: the first one is named
    args = (VesselState(*vals[:6]), VesselState(*vals[6:12]), Geometry(*vals[12:16]), Disturbance(*vals[16:]))
    ctl, ref = FormationController(ControllerParams()), Reference(ControllerParams())
    with pytest.raises(ValueError) as got:
        ctl.update(0.01, *args)
    with pytest.raises(ValueError) as want:
        ref.update(0.01, *args)
    assert str(got.value) == str(want.value)
