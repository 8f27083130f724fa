"""``BatchController``: FormationController (controller.py) vectorized over L lanes, for batch
studies (sitl_plant/study/batch_sim.py): one lane is one follower of one run.

The same cascade, eq. by eq., over arrays (kernels in batch_math.py):

    formation errors (2)-(10) -> shunting (14)-(16) -> virtual velocity (12)/(17), Gamma_u clamped
      -> dirty derivatives (derivative.py) -> surge SMC (18)-(22) / (31), yaw SMC (23)-(30),
      the cp_rate yaw-rate loop or (32) -> lead filters (ACT_LAG_*) -> limits, anti-windup

Parameters come from the one table (params.py): ``BatchParams`` stacks one ``ControllerParams``
per lane; the structural rows (the enums and DIST_FF, which choose the branches) must be equal
across lanes, every numeric row may differ (a parameter grid is a batch). Results match the
scalar controller bit for bit (tests/test_batch.py), including the fault path: a lane whose
result is non-finite gets a zero command, a fault status and its filters reset, as
FormationController.update does. What the scalar path checks before it computes (finite inputs,
dt > 0) is the caller's here: the simulator only feeds finite states.
"""

from __future__ import annotations

import enum
from typing import Sequence

import numpy as np

from . import batch_math as bm
from .controller import ControllerStatus
from .params import PARAM_TABLE, ControllerParams, DynamicLaw, FeedForward, ShuntDisc, SwitchFn, VirtualLaw, YawMode

STATUS_FIELDS = ControllerStatus.field_names()
STRUCTURAL = tuple(p.key for p in PARAM_TABLE if isinstance(p.kind, type) and issubclass(p.kind, enum.IntEnum)) + ("dist_ff",)
_FILTERS = ("gu", "gv", "gr", "dv")  # dirty derivatives of Gamma_u, Gamma_v, r_ref, d_v
_STATE = ("v_x", "v_y", "v_psi", "int_surge", "int_yaw") + tuple(f"z_{n}" for n in _FILTERS) \
    + tuple(f"primed_{n}" for n in _FILTERS) + ("lead_x_u", "lead_y_u", "lead_x_r", "lead_y_r", "lead_primed_u",
                                                 "lead_primed_r")


class BatchParams:
    """One attribute per row of PARAM_TABLE: a float64 scalar when every lane has the same value,
    else an (L,) array; structural rows (STRUCTURAL) are single values and must agree."""

    def __init__(self, lanes: Sequence[ControllerParams]) -> None:
        if not lanes:
            raise ValueError("BatchParams: no lanes")
        self.n_lanes = len(lanes)
        for p in PARAM_TABLE:
            vals = [getattr(q, p.key) for q in lanes]
            if p.key in STRUCTURAL:
                if any(v != vals[0] for v in vals):
                    raise ValueError(f"BatchParams: {p.name} differs between lanes (a batch shares its structure)")
                setattr(self, p.key, vals[0])
            else:
                arr = np.array(vals, dtype=float)
                setattr(self, p.key, np.float64(arr[0]) if np.all(arr == arr[0]) else arr)


class BatchController:
    """L FormationControllers at once; ``update`` is FormationController.update per lane."""

    def __init__(self, params: BatchParams) -> None:
        p = self.params = params
        self.n = p.n_lanes
        self.hull = (p.mdl_m11, p.mdl_m22, p.mdl_m33, p.mdl_d11, p.mdl_d22, p.mdl_d33)
        self._bl = p.sw_fn == SwitchFn.SAT
        self._k = np.where(p.k_per_d > 0.0, p.k_per_d * p.cp_offset_m, p.k)
        self.reset()

    def reset(self, lanes=None) -> None:
        """V = 0, integrals = 0, every filter unprimed; all lanes, or the boolean mask ``lanes``."""
        for name in _STATE:
            if lanes is None:
                setattr(self, name, np.zeros(self.n, dtype=bool if "primed" in name else float))
            else:
                getattr(self, name)[lanes] = False if "primed" in name else 0.0

    def update(self, dt_s: float, own: np.ndarray, leader, geom, dist: np.ndarray | None = None,
               active: np.ndarray | None = None):
        """One tick. own (L, 6); leader: 6 scalars or (L,) arrays (x, y, psi, u, v, r); geom:
        (dist_m, angle_rad, dist_rate_ms, angle_rate_rads), each scalar or (L,); dist (L, 3) the
        loads estimate (used when DIST_FF = 1). active: lanes that run (others keep their state and
        get a zero command with the idle status, as controller.idle_status).
        Returns (tau (L, 2), status (25, L) in ControllerStatus order)."""
        saved = {n: getattr(self, n).copy() for n in _STATE} if active is not None else None
        with np.errstate(all="ignore"):
            out = self._update(dt_s, own, leader, geom, dist)
        ok = np.isfinite(out[20]) & np.isfinite(out[21]) & np.isfinite(out[5]) & np.isfinite(out[6]) \
            & np.isfinite(out[7]) & np.isfinite(out[16]) & np.isfinite(out[17])
        status = np.array(np.broadcast_arrays(*out), dtype=float)
        if not ok.all():
            self.reset(~ok)
            status[:, ~ok] = _fault_column(True)[:, None]
        good = ok if active is None else ok & active
        self.v_x, self.v_y, self.v_psi = (np.where(good, status[j], getattr(self, n))
                                          for j, n in ((5, "v_x"), (6, "v_y"), (7, "v_psi")))
        self.int_surge = np.where(good, status[16], self.int_surge)
        self.int_yaw = np.where(good, status[17], self.int_yaw)
        if active is not None and not active.all():
            for n, old in saved.items():
                np.copyto(getattr(self, n), old, where=~active)
            status[:, ~active] = _fault_column(False)[:, None]
        return status[20:22].T, status  # tau (L, 2), Fortran order: contiguous columns

    def _update(self, dt, own, leader, geom, dist):
        p = self.params
        u, v, r = own[:, 3], own[:, 4], own[:, 5]
        err = bm.formation_errors((own[:, 0], own[:, 1], own[:, 2]), leader[:3], *geom, p.cp_offset_m)  # (2)-(10)
        vx, vy, vp, g_u, g_v, g_r = self._virtual_velocity(dt, err, leader[3:], r, geom)
        g_u_dot = self._derivative("gu", g_u, dt, p.deriv_tau_s)
        g_v_dot = self._derivative("gv", g_v, dt, p.deriv_tau_s)
        if p.dist_ff:
            d_u, d_v, d_r = dist[:, 0], dist[:, 1], dist[:, 2]
            d_v_dot = self._derivative("dv", d_v, dt, 0.0)
        else:
            d_u = d_v = d_r = d_v_dot = 0.0
        tau_u_unsat, tau_u, s_surge, int_u = self._surge(dt, u, v, r, g_u, g_u_dot, d_u)
        r_ref, tau_r_unsat, tau_r, s_yaw, int_r = self._yaw(dt, u, v, r, tau_u, g_v, g_v_dot, g_r,
                                                            (d_u, d_v, d_v_dot, d_r))
        return (err[0], err[1], err[2], err[5], err[6], vx, vy, vp, g_u, g_v, g_r, g_u_dot, g_v_dot, r_ref,
                s_surge, s_yaw, int_u, int_r, tau_u_unsat, tau_r_unsat, tau_u, tau_r,
                tau_u != tau_u_unsat, tau_r != tau_r_unsat, False)

    def _virtual_velocity(self, dt, err, leader_vel, r, geom):
        """Shunting (16) and (17), or raw errors and (12); Gamma_u clamped."""
        p = self.params
        d, (dist_m, angle_rad) = p.cp_offset_m, geom[:2]
        if p.virtual == VirtualLaw.BIOINSPIRED:
            exact = p.sh_disc == ShuntDisc.EXACT
            vx = bm.shunting_step(self.v_x, err[0], p.sh_a1, p.sh_b1, p.sh_d1, dt, exact)  # (16)
            vy = bm.shunting_step(self.v_y, err[1], p.sh_a2, p.sh_b2, p.sh_d2, dt, exact)
            vp = bm.shunting_step(self.v_psi, err[2], p.sh_a3, p.sh_b3, p.sh_d3, dt, exact)
            g_u, g_v, g_r = bm.bioinspired_velocity(err, vx, vy, vp, leader_vel, r, dist_m, angle_rad, d, self._k,
                                                    p.k3, p.vl_sign, p.ff_mode == FeedForward.GEOMETRY)  # (17)
        else:
            vx, vy, vp = err[0], err[1], err[2]
            g_u, g_v, g_r = bm.backstepping_velocity(err, leader_vel, r, dist_m, angle_rad, d, p.k1, p.k2, p.k3,
                                                     p.vl_sign)  # (12)
        g_u = bm.py_min(bm.py_max(g_u, p.u_ref_min_ms), p.u_ref_max_ms)
        return vx, vy, vp, g_u, g_v, g_r

    def _surge(self, dt, u, v, r, g_u, g_u_dot, d_u):
        """SMC (18)-(22) with conditional integration, or (31); lead filter; limited."""
        p = self.params
        int_u = self.int_surge
        if p.dynamic == DynamicLaw.SMC:
            inc_u = (u - g_u) * dt
            tau_unsat, s_surge = bm.surge_smc(self.hull, u, v, r, g_u, g_u_dot, self.int_surge + inc_u, p.smc_lam1,
                                              p.smc_eta1, p.smc_phi1, self._bl, d_u)  # (18)-(22)
            int_u = bm.integrate_conditionally(self.int_surge, inc_u, -1.0, tau_unsat, p.tau_u_max_n)
        else:
            tau_unsat, s_surge = bm.backstepping_surge(self.hull, u, v, r, g_u, g_u_dot, p.bs_k6), np.nan  # (31)
        tau_unsat = self._lead("u", tau_unsat, dt, p.act_lag_u_s)  # ACT_LAG_U_S
        return tau_unsat, bm.clamp(tau_unsat, p.tau_u_max_n), s_surge, int_u

    def _yaw(self, dt, u, v, r, tau_u, g_v, g_v_dot, g_r, loads):
        """Printed sway SMC (23)-(30), the cp_rate yaw-rate loop, or (32); lead filter; limited."""
        p, hull = self.params, self.hull
        d_u, d_v, d_v_dot, d_r = loads
        int_r = self.int_yaw
        if p.yaw_mode == YawMode.CP_RATE:
            r_ref = bm.clamp(r + (g_v - v) / p.cp_offset_m, p.yr_max)  # lateral row at the control point
        else:
            r_ref = g_r
        r_ref_dot = self._derivative("gr", r_ref, dt, p.deriv_tau_s)
        if p.dynamic == DynamicLaw.SMC and p.yaw_mode == YawMode.PRINTED:
            u_dot = (hull[1] * v * r - hull[3] * u + tau_u + d_u) / hull[0]  # surge row of (1)
            inc_r = (v - g_v) * dt
            gains = (p.smc_lam2, p.smc_eta2, p.smc_phi2, p.smc_kv, p.kv_sign, p.sw2_sign, p.uf_min_ms, self._bl)
            tau_unsat, s_yaw = bm.sway_yaw_smc(hull, u, v, r, u_dot, g_v, g_v_dot, self.int_yaw + inc_r, gains,
                                               d_v, d_v_dot, d_r)  # (23)-(30)
            int_r = bm.integrate_conditionally(self.int_yaw, inc_r, p.sw2_sign, tau_unsat, p.tau_r_max_nm)
        elif p.dynamic == DynamicLaw.SMC:
            inc_r = (r - r_ref) * dt
            tau_unsat, s_yaw = bm.yaw_rate_smc(hull, u, v, r, r_ref, r_ref_dot, self.int_yaw + inc_r, p.yr_lam,
                                               p.yr_eta, p.yr_phi, self._bl, d_r)
            int_r = bm.integrate_conditionally(self.int_yaw, inc_r, -1.0, tau_unsat, p.tau_r_max_nm)
        else:
            tau_unsat, s_yaw = bm.backstepping_yaw(hull, u, v, r, r_ref, r_ref_dot, p.bs_k7), np.nan  # (32)
        tau_unsat = self._lead("r", tau_unsat, dt, p.act_lag_r_s)  # ACT_LAG_R_S
        return r_ref, tau_unsat, bm.clamp(tau_unsat, p.tau_r_max_nm), s_yaw, int_r

    def _derivative(self, name, x, dt, tau_s):
        """derivative.DirtyDerivative.update per lane: 0 and z = x on the first sample."""
        z, primed = getattr(self, f"z_{name}"), getattr(self, f"primed_{name}")
        y = np.where(primed, (x - z) / (tau_s + dt), 0.0)
        setattr(self, f"z_{name}", np.where(primed, z + dt * y, x))
        setattr(self, f"primed_{name}", np.ones(self.n, dtype=bool))
        return y

    def _lead(self, ch, x, dt, lag_s):
        """derivative.LeadCompensator.update per lane: (T s + 1)/(alpha T s + 1), none where T = 0."""
        if not np.any(lag_s > 0.0):
            return x
        xo, yo, primed = getattr(self, f"lead_x_{ch}"), getattr(self, f"lead_y_{ch}"), getattr(self, f"lead_primed_{ch}")
        a = self.params.act_lead_alpha * lag_s / dt
        y = np.where(primed, (a * yo + (lag_s / dt) * (x - xo) + x) / (a + 1.0), x)
        on = np.broadcast_to(lag_s > 0.0, (self.n,))
        setattr(self, f"lead_x_{ch}", np.where(on, x, xo))
        setattr(self, f"lead_y_{ch}", np.where(on, y, yo))
        setattr(self, f"lead_primed_{ch}", primed | on)
        return np.where(on, y, x)


def _fault_column(fault: bool) -> np.ndarray:
    """controller._fault_status (fault) / idle_status (not): NaN but a zero command and the flags."""
    col = np.full(len(STATUS_FIELDS), np.nan)
    col[20:25] = (0.0, 0.0, 0.0, 0.0, 1.0 if fault else 0.0)
    return col
